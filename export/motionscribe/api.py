"""The Python API: a model bundle (public/models/<id>/) run the way the app runs it, through ONNX Runtime and
the contract sampler (contracts/README.md), so a seed gives the app's tokens and motion.

    from motionscribe.api import Bundle
    bundle = Bundle("../public/models/bandai")
    motion = bundle.generate("a person bows politely", seed=7)          # auto duration, manifest defaults
    motion.frames                                                      # float32 [T, 18, 2], motion units
    bundle.generate("a person waves", generator="ar_conv2d_k512", seconds=3, seed=1, guidance_scale=2.0)
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Sequence
import warnings

import numpy as np

from . import provenance, sampling, step_functions
from .requests import RequestError, check_prefix, check_prompt, check_prompt_tokens, check_sampling, check_seconds, \
    check_seed, check_token_count
from .manifest import validate_bundle
from .onnx_export import session
from .sampling import SamplerSettings
from .generated import GeneratedMotion
from .understanding import Understanding, UnderstoodAs


@dataclass
class Text:
    """One prompt (batch of 1): its text-tokenizer ids and the text encoder's outputs."""
    ids: np.ndarray                 # int64 [1, L]
    token_states: np.ndarray        # float32 [1, L, H]
    mask: np.ndarray                # int64 [1, L]
    sentence: np.ndarray            # float32 [1, H]


class OutOfDomainWarning(UserWarning):
    """The prompt is unlike anything the bundle was trained on (or not English); the motion is still made."""


def token_count_for_seconds(seconds: float, fps: float, downsample: int, max_tokens: int) -> int:
    """round(seconds * fps / downsample), clamped to 1..max_tokens (web/engine/duration.ts); seconds that are
    not a positive finite number raise RequestError."""
    return max(1, min(max_tokens, round(check_seconds(seconds) * fps / downsample)))


class Bundle:
    """One bundle folder; ONNX sessions open on first use."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.manifest = validate_bundle(self.folder)
        self._sessions: dict[str, object] = {}

    def session(self, entry: dict):
        if entry["file"] not in self._sessions:
            self._sessions[entry["file"]] = session(self.folder / entry["file"])
        return self._sessions[entry["file"]]

    @cached_property
    def understanding(self) -> Understanding | None:
        """The bundle's understanding file (manifest `understanding`), None when it has none."""
        entry = self.manifest.get("understanding")
        if not entry:
            return None
        return Understanding.load(self.folder / entry["file"], self.manifest["text_encoder"]["onnx"]["sha256"])

    def check_style(self, style: str) -> None:
        """A style-menu style must be one of the bundle's; RequestError otherwise, before any model runs."""
        if self.understanding is None:
            raise RequestError("This bundle has no understanding file, so it offers no style menu")
        if style not in self.understanding.style_ids:
            raise RequestError(f"Unknown style {style!r}; this bundle knows: {', '.join(self.understanding.style_ids)}")

    def condition(self, text: str, style: str | None, encoded: Text | None = None,
                  understood: UnderstoodAs | None = None) -> tuple[str, Text]:
        """What the generator reads for `text` and its encoding: the prompt itself, or with a style-menu `style`
        (checked by check_style) the style caption of the content it is understood as. `encoded` and
        `understood`: the prompt's encoding and reading when already made."""
        encoded = self.encode_text(text) if encoded is None else encoded
        if style is None:
            return text, encoded
        understood = self.understand(text, encoded.sentence) if understood is None else understood
        caption = self.understanding.conditioning(text, understood, style)
        return caption, self.encode_text(caption)

    def understand(self, text: str, sentence: np.ndarray | None = None) -> UnderstoodAs | None:
        """How `text` is understood (nearest known content and style, in or out of domain); None without an
        understanding file. `sentence` is the prompt's embedding when already encoded."""
        if self.understanding is None:
            return None
        return self.understanding(text, self.encode_text(text).sentence[0] if sentence is None else sentence[0])

    @cached_property
    def _text_tokenizer(self):
        from tokenizers import Tokenizer

        te = self.manifest["text_encoder"]
        tokenizer = Tokenizer.from_file(str(self.folder / te["tokenizer_dir"] / "tokenizer.json"))
        tokenizer.no_padding()  # tokenizer.json pads to 128; the app feeds one unpadded prompt
        tokenizer.no_truncation()  # a prompt over max_tokens is refused (encode_text), never silently cut
        return tokenizer

    def encode_text(self, text: str) -> Text:
        """Tokenizes and encodes one prompt as the app does (web/engine/text.ts): a blank prompt, or one longer
        than the text encoder's max_tokens, raises RequestError."""
        check_prompt(text)
        encoding = self._text_tokenizer.encode(text)
        check_prompt_tokens(len(encoding.ids), self.manifest["text_encoder"]["max_tokens"])
        ids = np.asarray([encoding.ids], np.int64)
        mask = np.asarray([encoding.attention_mask], np.int64)
        states, sentence = self.session(self.manifest["text_encoder"]["onnx"]).run(
            None, {"input_ids": ids, "attention_mask": mask})
        return Text(ids, states, mask, sentence)

    def generator(self, generator_id: str | None = None) -> dict:
        generators = self.manifest["generators"]
        if not generators:
            raise ValueError(f"bundle {self.manifest['id']} has no generator")
        if generator_id is None:
            return generators[0]
        for gen in generators:
            if gen["id"] == generator_id:
                return gen
        raise ValueError(f"bundle {self.manifest['id']} has no generator {generator_id!r} "
                         f"(it has {', '.join(g['id'] for g in generators)})")

    def tokenizer(self, tokenizer_id: str) -> dict:
        return next(t for t in self.manifest["tokenizers"] if t["id"] == tokenizer_id)

    def length_logits(self, gen: dict, text: Text) -> np.ndarray | None:
        if "length_estimator" not in gen:
            return None
        (logits,) = self.session(gen["length_estimator"]).run(None, {"sentence_embedding": text.sentence})
        return logits[0]

    def min_auto_tokens(self, gen: dict, text: Text, settings: SamplerSettings) -> int:
        """An autoregressive generator's auto-duration floor for this prompt."""
        return sampling.min_auto_tokens(self.length_logits(gen, text), settings.min_length_quantile, gen["max_tokens"])

    def tokens(self, gen: dict, text: Text, settings: SamplerSettings, seed: int, token_count: int | None,
               kept: np.ndarray | None = None, editable: np.ndarray | None = None,
               prefix: Sequence[int] = ()) -> np.ndarray:
        """The contract sampler's codes [N, columns]; token_count None is auto duration. `prefix` (autoregressive
        only) keeps those first codes and writes the rest."""
        tok = self.tokenizer(gen["tokenizer"])
        guided = settings.guidance_scale != 1
        if len(prefix) and gen["kind"] != "autoregressive":
            raise RequestError(f"A prefix needs an autoregressive generator; {gen['id']} is {gen['kind']} "
                               f"(regenerate a span by inpainting instead)")
        if gen["kind"] == "autoregressive":
            floor = 1 if token_count is not None else self.min_auto_tokens(gen, text, settings)
            step_fn = step_functions.OrtAutoregressiveStep(self.session(gen["onnx"]), self.session(gen["text_onnx"]),
                                                           text.token_states, text.mask, gen["cache"], guided)
            codes = sampling.generate_autoregressive(step_fn, special_tokens=gen["special_tokens"],
                                                     max_tokens=gen["max_tokens"], seed=seed, settings=settings,
                                                     n_tokens=token_count, min_tokens=floor, prefix=prefix)
            return np.asarray(codes, np.int64).reshape(-1, 1)
        if token_count is None:
            logits = self.length_logits(gen, text)
            if logits is None:
                raise ValueError(f"generator {gen['id']} has no length estimator; give seconds or token_count")
            token_count = sampling.auto_length(logits, gen["max_tokens"])
        model_fn = step_functions.OrtMaskedModel(self.session(gen["onnx"]), text.token_states, text.mask, guided)
        return sampling.generate_masked(model_fn, n_tokens=token_count, columns=tok["columns"],
                                        codebook_size=tok["codebook_size"], special_tokens=gen["special_tokens"],
                                        seed=seed, settings=settings, kept=kept, editable=editable,
                                        max_tokens=gen["max_tokens"])

    def encode(self, tokenizer_id: str, motion: np.ndarray) -> np.ndarray:
        """A motion [T, 18, 2] (motion units) to its codes [ceil(T / downsample), columns], padded with its last
        frame to a whole number of tokens as the motion contract asks."""
        tok = self.tokenizer(tokenizer_id)
        motion = np.asarray(motion, np.float32)
        extra = -len(motion) % tok["downsample"]
        padded = np.concatenate([motion, np.repeat(motion[-1:], extra, 0)]) if extra else motion
        (codes,) = self.session(tok["encoder"]).run(None, {"motion": padded[None]})
        return np.asarray(codes[0], np.int64).reshape(len(padded) // tok["downsample"], tok["columns"])

    def decode(self, tokenizer_id: str, tokens: np.ndarray) -> np.ndarray:
        tok = self.tokenizer(tokenizer_id)
        batch = tokens.reshape(1, -1) if tok["columns"] == 1 else tokens[None]
        (motion,) = self.session(tok["decoder"]).run(None, {"tokens": np.asarray(batch, np.int64)})
        return motion[0]

    def chain(self, prompt, *, generator: str | None = None, seconds: float | str = "auto", seed: int = 0,
              joint_compositing: bool | None = None, style: str | None = None, **sampling_overrides):
        """Chained and composed generation (contracts/README.md, "Editing, chaining and composing"): `prompt` is
        a text split by the chain rule ("walk forward, then wave with the right hand, then bow"), or a list of
        segment texts or motionscribe.editing_bundle.Segment; each segment's "while" splits it into a base and a
        body-part prompt ("walk while waving the right hand"). `seconds` is every text segment's duration.
        Segments are generated with seeds seed + 2i (base) and seed + 2i + 1 (part), joined by unconditional
        in-betweening at the seams and decoded once, so a chain may run past max_tokens. Needs a masked
        generator, by default the bundle's first (one plain segment also runs on an autoregressive one).
        A composed segment's motion is joint-composited (contracts/README.md, "Joint compositing"): the joints
        outside its parts as the base made them, its parts re-attached to them; joint_compositing=False (the
        contract's default when None) gives the whole map's decode instead, which a composite keeps as
        `decoded`. `style` (the style menu, as in generate): every segment's and part's prompt is read as the
        style caption of its understood content. Returns an editing_bundle.ChainedMotion; bad requests raise
        RequestError as generate's do, plus too many segments and unknown body parts."""
        from . import editing_bundle

        masked = [g["id"] for g in self.manifest["generators"] if g["kind"] == "masked"]
        gen = self.generator(generator if generator is not None or not masked else masked[0])
        settings = SamplerSettings.from_defaults(gen["defaults"], **sampling_overrides)
        check_sampling(settings)
        seed = check_seed(seed)
        if style is not None:
            self.check_style(style)
        return editing_bundle.generate_chain(self, editing_bundle.segments_of(prompt, seconds), gen, settings, seed,
                                             joint_compositing=joint_compositing, style=style)

    def edit(self, motion: GeneratedMotion, prompt: str, *, steps: tuple[int, int] | None = None,
             parts: Sequence[str] = (), seed: int = 0, joint_compositing: bool | None = None, **sampling_overrides):
        """Span and part editing of a masked generator's motion, as the app's edit panel resamples a selection:
        token steps [start, end) (None: all) of `parts` (body part names; none: every column) regenerated under
        `prompt`, every other token kept, the frames joint-composited (contracts/README.md, "Joint compositing";
        joint_compositing=False for the whole decode). Returns an editing_bundle.EditedMotion whose provenance adds a
        "resample" edit. See motionscribe.editing_bundle.edit_parts."""
        from . import editing_bundle

        return editing_bundle.edit_parts(self, motion, prompt, steps=steps, parts=parts, seed=seed,
                                         joint_compositing=joint_compositing, **sampling_overrides)

    def request_token_count(self, gen: dict, seconds: float | str,
                            token_count: int | None) -> tuple[int | None, float | None]:
        """A request's duration as (token count or None for auto, clamped_from): an exact token_count in
        1..max_tokens, else `seconds` ("auto" or positive seconds, clamped to 1..max_tokens tokens as the browser
        does, clamped_from then the seconds asked for)."""
        if token_count is not None:
            return check_token_count(token_count, gen["max_tokens"]), None
        if seconds == "auto":
            return None, None
        if isinstance(seconds, str):
            raise RequestError(f'Duration must be "auto" or a positive number of seconds, got {seconds!r}')
        downsample = self.tokenizer(gen["tokenizer"])["downsample"]
        fps = float(self.manifest["motion"]["fps"])
        token_count = token_count_for_seconds(seconds, fps, downsample, gen["max_tokens"])
        return token_count, None if token_count == round(float(seconds) * fps / downsample) else float(seconds)

    def generate(self, text: str, *, generator: str | None = None, seconds: float | str = "auto",
                 token_count: int | None = None, seed: int = 0, prefix: Sequence[int] = (),
                 style: str | None = None, **sampling_overrides) -> GeneratedMotion:
        """Text to motion as the app's engine does it: `seconds` "auto" or a duration, or an exact
        token_count; sampling overrides (temperature, top_k, top_p, guidance_scale, steps) over the
        generator's manifest defaults.

        The request keeps the browser's rules (motionscribe.requests), checked before any model runs, each
        refusal a RequestError naming the limit: a blank prompt or one over the text encoder's max_tokens;
        seconds that are not a positive finite number; a token_count outside 1..max_tokens; a seed that is not
        a whole number; sampling settings out of range. Seconds longer (or shorter) than the generator's
        1..max_tokens tokens are clamped to the nearest, as the browser does, and the motion's clamped_from
        records the seconds asked for.

        `prefix` (autoregressive generators): keep these first codes (say a motion's tokens[:k]) and write the
        rest, as contracts/README.md's "Autoregressive prefix" says; the motion then has at least k + 1 tokens,
        and a fixed duration must exceed k tokens.

        `style` (a style id of the bundle's understanding file, the app's style menu): the generator reads the
        style caption of the content the prompt is understood as instead of the prompt itself
        (motionscribe.understanding); an unknown style is a RequestError listing the known ones.

        The motion's understood_as says how the prompt was read (nearest known content and style); a prompt
        outside what the bundle was trained on, or not in English, also warns OutOfDomainWarning (the motion is
        still made, as in the app)."""
        gen = self.generator(generator)
        settings = SamplerSettings.from_defaults(gen["defaults"], **sampling_overrides)
        check_sampling(settings)
        seed = check_seed(seed)
        check_prompt(text)
        fps = float(self.manifest["motion"]["fps"])
        exact = token_count is not None
        token_count, clamped_from = self.request_token_count(gen, seconds, token_count)
        # the duration asked for, as provenance records it: "auto", seconds, or an exact count's seconds
        asked = token_count * self.tokenizer(gen["tokenizer"])["downsample"] / fps if exact else seconds
        if len(prefix) and gen["kind"] == "autoregressive":
            check_prefix(prefix, gen["special_tokens"]["end"], gen["max_tokens"], token_count)
        if style is not None:
            self.check_style(style)
        encoded = self.encode_text(text)
        understood = self.understand(text, encoded.sentence)
        if understood is not None and not understood.in_domain:
            warnings.warn(understood.message(self.understanding.known), OutOfDomainWarning, stacklevel=2)
        conditioning, encoded = self.condition(text, style, encoded, understood)
        codes = self.tokens(gen, encoded, settings, seed, token_count, prefix=prefix)
        made = provenance.generation_provenance(self.manifest, gen, prompt=text, seed=seed, duration=asked,
                                                token_count=len(codes), settings=settings, prefix=prefix,
                                                style=style, conditioning=conditioning)
        return GeneratedMotion(self.decode(gen["tokenizer"], codes), codes, fps, gen["id"], seed, settings,
                               clamped_from, understood, made)
