"""Joint compositing (contracts/README.md, "Joint compositing"): kept joints keep their values bit for bit,
edited parts keep their decoded shape and hang from the kept body's parent joint, frames the edit did not
reach stay as they were; and a composed chain through the fixture bundle is that composite of its decodes."""
import numpy as np
import pytest

from motionscribe import editing, editing_bundle
from motionscribe.api import Bundle
from motionscribe.editing import EDITING, composite_parts
from motionscribe.editing_bundle import Segment
from motionscribe.paths import MODELS_DIR

PARTS = dict(EDITING.body_parts)
ROOT = sorted(PARTS[EDITING.root_part])


def frames(rng, T=12):
    return rng.normal(size=(T, 18, 2)).astype(np.float32)


def edit_of(rng, previous_decode, frames_changed):
    """A new decode equal to the old one but on `frames_changed`."""
    decode = previous_decode.copy()
    decode[frames_changed] = frames(rng, len(frames_changed))
    return decode


@pytest.mark.parametrize("part", [p for p in EDITING.part_names if p != EDITING.root_part])
def test_a_part_edit_keeps_every_other_joint_and_reattaches_the_part(part):
    rng = np.random.default_rng(1)
    previous = frames(rng)
    changed = [3, 4, 5, 6]
    decode = edit_of(rng, previous, changed)
    out = composite_parts(previous, previous, decode, [part])
    joints = sorted(PARTS[part])
    others = [j for j in range(18) if j not in joints]
    assert out[:, others].tobytes() == previous[:, others].tobytes()
    untouched = [f for f in range(12) if f not in changed]
    assert out[untouched].tobytes() == previous[untouched].tobytes()
    parent = EDITING.parents[part]
    # the part's shape relative to its parent is the new decode's; its parent is where the kept body has it
    np.testing.assert_allclose(out[changed][:, joints] - previous[changed][:, [parent]],
                               decode[changed][:, joints] - decode[changed][:, [parent]], atol=1e-6)
    assert not np.allclose(out[changed][:, joints], previous[changed][:, joints])


def test_a_torso_edit_carries_the_kept_parts_to_the_new_torso():
    rng = np.random.default_rng(2)
    previous = frames(rng)
    decode = edit_of(rng, previous, list(range(12)))
    out = composite_parts(previous, previous, decode, ["torso", "head"])
    assert out[:, ROOT].tobytes() == decode[:, ROOT].tobytes()
    head = sorted(PARTS["head"])
    assert out[:, head].tobytes() == decode[:, head].tobytes()       # edited with the torso: copied
    for name in ("right arm", "left leg"):
        joints, parent = sorted(PARTS[name]), EDITING.parents[name]
        np.testing.assert_allclose(out[:, joints] - decode[:, [parent]], previous[:, joints] - previous[:, [parent]],
                                   atol=1e-6)


def test_every_part_edited_is_the_new_decode_where_it_differs_and_the_previous_motion_elsewhere():
    rng = np.random.default_rng(3)
    previous_decode = frames(rng)
    previous = previous_decode + 0.5          # a motion shown before that is itself a composite
    decode = edit_of(rng, previous_decode, [7, 8])
    out = composite_parts(previous, previous_decode, decode, list(EDITING.part_names))
    assert out[[7, 8]].tobytes() == decode[[7, 8]].tobytes()
    assert np.delete(out, [7, 8], 0).tobytes() == np.delete(previous, [7, 8], 0).tobytes()
    # a column without a body part counts as every part
    assert composite_parts(previous, previous_decode, decode, ["column 7"]).tobytes() == out.tobytes()


def test_a_continuation_takes_the_new_frames_as_decoded():
    rng = np.random.default_rng(4)
    previous = frames(rng, 8)
    decode = np.concatenate([previous, frames(rng, 4)])
    out = composite_parts(previous, previous, decode, list(EDITING.part_names))
    assert out.tobytes() == decode.tobytes()
    with pytest.raises(ValueError, match="at least"):
        composite_parts(previous, previous, decode[:4], ["head"])


def test_no_edit_changes_nothing():
    rng = np.random.default_rng(5)
    previous = frames(rng)
    assert composite_parts(previous, previous, previous.copy(), ["right arm"]).tobytes() == previous.tobytes()


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


def test_a_composed_chain_keeps_the_base_joints_outside_its_parts(bundle):
    prompt = "a person walks while raising the left arm"
    motion = bundle.chain(prompt, seed=5)
    whole = bundle.chain(prompt, seed=5, joint_compositing=False)
    assert whole.decoded is None and motion.decoded.tobytes() == whole.frames.tobytes()
    assert motion.tokens.tobytes() == whole.tokens.tobytes()
    gen = bundle.generator("masked_joint2d")
    kept = bundle.decode(gen["tokenizer"], editing_bundle.base_map(motion.tokens, motion.segments, motion.seams))
    arm = sorted(PARTS["left arm"])
    others = [j for j in range(18) if j not in arm]
    assert motion.frames[:, others].tobytes() == kept[:, others].tobytes()
    assert not np.array_equal(motion.frames, motion.decoded)
    # the base map is the base tokens on the part's columns
    (segment,) = motion.segments
    base = editing_bundle.base_map(motion.tokens, motion.segments, motion.seams)
    assert (base[:, list(segment.columns)] == segment.base_tokens[:, list(segment.columns)]).all()


def test_a_plain_chain_is_not_composited(bundle):
    motion = bundle.chain("walk forward, then bow", seed=3)
    assert motion.decoded is None


def test_the_composite_goldens_tell_the_rules_apart():
    import json

    from motionscribe import goldens
    from motionscribe.golden_io import tensor_from_json

    cases = {c["name"]: c for c in json.loads((goldens.GOLDEN_DIR / "fixture_editing.json").read_text())["composites"]}
    arm = cases["right_arm"]
    out, previous, decoded = (tensor_from_json(arm[k]) for k in ("frames", "previous", "decoded"))
    assert not np.array_equal(out, previous) and not np.array_equal(out, decoded)
    assert (out == previous).all(axis=(1, 2)).any()        # frames the edit did not reach
    assert cases["every_part"]["frames"] == cases["a_column_without_a_part"]["frames"]


def test_bundle_edit_regenerates_the_selection_and_keeps_the_other_joints(bundle):
    import json

    import jsonschema

    from motionscribe.paths import REPO_ROOT
    from motionscribe.requests import RequestError

    motion = bundle.generate("a person walks forward", generator="masked_joint2d", seed=3, token_count=12)
    edited = bundle.edit(motion, "waving the right hand", steps=(2, 8), parts=["right arm"], seed=9)
    whole = bundle.edit(motion, "waving the right hand", steps=(2, 8), parts=["right arm"], seed=9,
                        joint_compositing=False)
    gen = bundle.generator("masked_joint2d")
    column = editing.part_columns(["right arm"], bundle.tokenizer(gen["tokenizer"]).get("joint_groups"), 6)[0]
    selected = np.zeros(motion.tokens.shape, bool)
    selected[2:8, column] = True
    assert (edited.tokens[~selected] == motion.tokens[~selected]).all() and (edited.tokens != motion.tokens).any()
    assert edited.tokens.tobytes() == whole.tokens.tobytes() and whole.decoded is None
    assert edited.decoded.tobytes() == whole.frames.tobytes()
    arm = sorted(PARTS["right arm"])
    others = [j for j in range(18) if j not in arm]
    assert edited.frames[:, others].tobytes() == motion.frames[:, others].tobytes()
    assert not np.array_equal(whole.frames[:, others], motion.frames[:, others])   # the decoder's column mixing
    # a second edit composites against the first one's whole decode, so the arm's earlier frames stay put
    again = bundle.edit(edited, "a person bows", steps=(10, 12), parts=["left leg"], seed=4)
    assert again.frames[:, arm].tobytes() == edited.frames[:, arm].tobytes()
    assert again.provenance["edits"][-1] == {"kind": "resample", "start_step": 10, "end_step": 12,
                                             "parts": ["left leg"], "prompt": "a person bows", "seed": 4,
                                             "token_count": 12}
    schema = jsonschema.Draft7Validator(json.loads((REPO_ROOT / "contracts" / "motion.schema.json").read_text()))
    document = {"format": "motionscribe.motion", "format_version": 1, "fps": again.fps, "y_axis": "down",
                "frames": again.frames[:1].tolist(), "provenance": again.provenance}
    assert not [e.message for e in schema.iter_errors(document)]
    with pytest.raises(RequestError, match="masked generator"):
        bundle.edit(bundle.generate("a person bows", generator="ar_conv2d", seed=1), "a person bows")
    with pytest.raises(RequestError, match="within 0..12"):
        bundle.edit(motion, "a person bows", steps=(5, 5))
    with pytest.raises(RequestError, match="Unknown body part"):
        bundle.edit(motion, "a person bows", parts=["tail"])
