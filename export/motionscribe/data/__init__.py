"""Motion data pipeline: BVH / HumanML3D import, 2D projection, captions, mirroring, splits, storage."""
