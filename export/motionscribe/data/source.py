"""Read BVH clips from a source: the Bandai-Namco dataset's .tar(.xz) archive or a clone of its repo (data/
unpacked or still as data.zip), or your own clips: a folder of BVH files with any names (any case of .bvh,
zips inside are read too), a .zip of them, or a single .bvh file."""
from __future__ import annotations

import re
import tarfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

BANDAI_DIR = re.compile(r"Bandai-Namco-Research-Motiondataset-(\d+)")
NAME = re.compile(r"^(?P<dataset>dataset-\d+)_(?P<content>[^_]+)_(?P<style>[^_]+)_(?P<take>\d+)$")


class SourceError(ValueError):
    """A source that cannot be read at all (missing, not an archive, no BVH files)."""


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
    if p.lower().endswith(".bvh"):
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
            if p.suffix.lower() == ".zip":
                with zipfile.ZipFile(p) as zf:
                    yield from _from_zip(zf, str(p.parent.relative_to(source)) + "/")
            elif p.is_file() and (kind := _kind(rel)):
                yield Item(rel, kind, p.read_text(errors="replace"))
        return
    if not source.exists():
        raise SourceError(f"source {source} does not exist")
    if _kind(source.name) == "bvh":
        yield Item(source.name, "bvh", source.read_text(errors="replace"))
        return
    if zipfile.is_zipfile(source):
        with zipfile.ZipFile(source) as zf:
            yield from _from_zip(zf, "")
        return
    try:
        tf = tarfile.open(source, "r:*")
    except tarfile.TarError:
        raise SourceError(f"source {source} is not a folder, a .bvh file, a .zip or a .tar(.gz/.xz) archive") from None
    with tf:
        for m in tf:
            kind = _kind(m.name)
            if kind and m.isfile():
                yield Item(m.name, kind, tf.extractfile(m).read().decode("utf-8", "replace"))


def count_bvh(source: str | Path) -> int | None:
    """BVH files in a folder, zip or single file without reading them; None for a tar archive (counting would
    mean decompressing it twice)."""
    source = Path(source)
    if source.is_dir():
        n = 0
        for p in source.rglob("*"):
            if p.suffix.lower() == ".zip":
                with zipfile.ZipFile(p) as zf:
                    n += sum(1 for i in zf.infolist() if _kind(i.filename) == "bvh" and not i.is_dir())
            elif p.is_file() and _kind(p.name) == "bvh":
                n += 1
        return n
    if _kind(source.name) == "bvh":
        return 1
    if source.exists() and zipfile.is_zipfile(source):
        with zipfile.ZipFile(source) as zf:
            return sum(1 for i in zf.infolist() if _kind(i.filename) == "bvh" and not i.is_dir())
    return None


def parse_name(stem: str) -> dict | None:
    m = NAME.match(stem)
    return m.groupdict() if m else None


def dataset_of(path: str) -> str | None:
    m = BANDAI_DIR.search(path)
    return f"dataset-{m.group(1)}" if m else None
