"""Read the Bandai-Namco dataset from its .tar(.xz) archive or from a folder (a clone of the public repo,
with data/ unpacked or still as data.zip)."""
from __future__ import annotations

import re
import tarfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

NAME = re.compile(r"^(?P<dataset>dataset-\d+)_(?P<content>[^_]+)_(?P<style>[^_]+)_(?P<take>\d+)$")


@dataclass
class Item:
    path: str  # path inside the source
    kind: str  # "bvh", "json", "content_label", "style_label"
    text: str

    @property
    def stem(self) -> str:
        return Path(self.path).stem


def _kind(path: str) -> str | None:
    p = path.replace("\\", "/")
    if p.endswith(".bvh"):
        return "bvh"
    if p.endswith("cfg/content_label.txt"):
        return "content_label"
    if p.endswith("cfg/style_label.txt"):
        return "style_label"
    if p.endswith(".json") and "/data/" in "/" + p:
        return "json"
    return None


def _from_zip(zf: zipfile.ZipFile, prefix: str) -> Iterator[Item]:
    for info in zf.infolist():
        kind = _kind(info.filename)
        if kind and not info.is_dir():
            yield Item(prefix + info.filename, kind, zf.read(info).decode("utf-8", "replace"))


def iter_source(source: str | Path) -> Iterator[Item]:
    """Every BVH, label JSON and cfg label file, streamed (the archive is read once, in order)."""
    source = Path(source)
    if source.is_dir():
        for p in sorted(source.rglob("*")):
            rel = str(p.relative_to(source))
            if p.suffix == ".zip":
                with zipfile.ZipFile(p) as zf:
                    yield from _from_zip(zf, str(p.parent.relative_to(source)) + "/")
            elif p.is_file() and (kind := _kind(rel)):
                yield Item(rel, kind, p.read_text(errors="replace"))
        return
    if not source.exists():
        raise FileNotFoundError(source)
    with tarfile.open(source, "r:*") as tf:
        for m in tf:
            kind = _kind(m.name)
            if kind and m.isfile():
                yield Item(m.name, kind, tf.extractfile(m).read().decode("utf-8", "replace"))


def parse_name(stem: str) -> dict | None:
    m = NAME.match(stem)
    return m.groupdict() if m else None


def dataset_of(path: str) -> str | None:
    m = re.search(r"Motiondataset-(\d+)", path)
    return f"dataset-{m.group(1)}" if m else None
