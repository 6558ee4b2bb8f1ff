"""Motion file input: BVH reader and forward kinematics."""

from keyposes.io.bvh import Animation, BVHError, BVHWarning, load_bvh, parse_bvh

__all__ = ["Animation", "BVHError", "BVHWarning", "load_bvh", "parse_bvh"]
