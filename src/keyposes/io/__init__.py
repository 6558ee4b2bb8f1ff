"""Motion files: BVH reader and forward kinematics; BVH, keys-JSON and glTF writers."""

from keyposes.io.bvh import Animation, BVHError, BVHWarning, load_bvh, parse_bvh
from keyposes.io.bvh_write import format_bvh, write_bvh
from keyposes.io.gltf import write_gltf  # pygltflib only when writing
from keyposes.io.keys_json import keys_dict, write_keys_json

__all__ = ["Animation", "BVHError", "BVHWarning", "format_bvh", "keys_dict", "load_bvh",
           "parse_bvh", "write_bvh", "write_gltf", "write_keys_json"]
