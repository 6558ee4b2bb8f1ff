"""Package the Blender extension: keyposes_blender/ plus the wheels it needs, as one zip.

    python blender/build.py                      # dist/keyposes-<version>-linux_x64.zip
    python blender/build.py --platform linux-x64 windows-x64 macos-arm64

The zip holds the add-on's files at its root, a manifest with ``platforms`` and ``wheels``
filled in, and ``wheels/``: keyposes' own wheel (built from this checkout) and its
dependencies (numba, llvmlite, scipy) for Blender's Python (CPython 3.11 in Blender 4.2-4.5),
resolved against the numpy that Blender bundles (BLENDER_NUMPY), whose wheel is left out:
Blender's own numpy is used. Install it with Edit > Preferences > Get Extensions >
Install from Disk, or ``blender --command extension install-file -r user_default FILE``.
Wheels are downloaded with pip once and kept in build/blender-wheels/.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "blender" / "keyposes_blender"
CACHE = ROOT / "build" / "blender-wheels"

#: The numpy that Blender 4.5 LTS bundles (and the bpy 4.5 module on PyPI requires: >=1.26,
#: <2); keyposes needs numpy >= 1.24, and numba and scipy are resolved against this one.
BLENDER_NUMPY = "1.26.4"
BLENDER_PYTHON = "3.11"
#: Blender's platform names and the pip platform tags whose wheels run there.
PLATFORMS = {
    "linux-x64": ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "windows-x64": ["win_amd64"],
    "macos-arm64": ["macosx_11_0_arm64", "macosx_12_0_arm64", "macosx_14_0_arm64"],
    "macos-x64": ["macosx_10_9_x86_64", "macosx_10_15_x86_64", "macosx_11_0_x86_64"],
}


def project() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def pip(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pip", *args], check=True)


def own_wheel(out: Path) -> Path:
    """keyposes' wheel, built from a copy of this checkout's sources (so that no stale file
    of an earlier in-tree build/ can slip in), without dependencies."""
    src = out / "source"
    shutil.copytree(ROOT / "src", src / "src", ignore=shutil.ignore_patterns(
        "__pycache__", "*.egg-info", "*.nbi", "*.nbc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    pip("wheel", "--quiet", "--no-deps", "--wheel-dir", str(out), str(src))
    (wheel,) = out.glob("keyposes-*.whl")
    return wheel


def dependency_wheels(platform: str) -> list[Path]:
    """Wheels of keyposes' dependencies (but numpy) for Blender's Python on `platform`."""
    dest = CACHE / platform
    dest.mkdir(parents=True, exist_ok=True)
    tags = [arg for tag in PLATFORMS[platform] for arg in ("--platform", tag)]
    deps = [d for d in project()["dependencies"] if not d.startswith("numpy")]
    pip("download", "--quiet", "--dest", str(dest), "--only-binary=:all:",
        "--python-version", BLENDER_PYTHON, "--implementation", "cp", *tags,
        *deps, f"numpy=={BLENDER_NUMPY}")
    wanted = {d.split(">")[0].split("=")[0].split("<")[0].strip().lower() for d in deps}
    wanted.add("llvmlite")  # numba's own dependency
    wheels = []
    for name in sorted(wanted):
        found = sorted(dest.glob(f"{name}-*.whl"))
        if not found:
            raise SystemExit(f"build.py: no {name} wheel for {platform} in {dest}")
        wheels.append(found[-1])  # the newest, if earlier builds left older ones
    return wheels


def manifest(wheels: list[str], platforms: list[str]) -> str:
    """The packaged manifest: the source's, at keyposes' version, with platforms and wheels."""
    text = (SOURCE / "blender_manifest.toml").read_text()
    text = re.sub(r'(?m)^version = ".*"$', f'version = "{project()["version"]}"', text)
    listed = "".join(f'  "./wheels/{w}",\n' for w in wheels)
    return (text.rstrip("\n") + "\n\nplatforms = [" + ", ".join(f'"{p}"' for p in platforms)
            + "]\nwheels = [\n" + listed + "]\n")


def build(platforms: list[str], out_dir: Path) -> Path:
    version = project()["version"]
    with tempfile.TemporaryDirectory() as tmp:
        wheels = [own_wheel(Path(tmp))]
        for p in platforms:
            wheels += dependency_wheels(p)
        suffix = platforms[0].replace("-", "_") if len(platforms) == 1 else "multi"
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / f"keyposes-{version}-{suffix}.zip"
        partial = target.with_suffix(".zip.part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("blender_manifest.toml", manifest([w.name for w in wheels], platforms))
            for f in sorted(SOURCE.glob("*.py")):
                z.write(f, f.name)
            for w in wheels:
                z.write(w, f"wheels/{w.name}", compress_type=zipfile.ZIP_STORED)
        partial.replace(target)
    return target


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--platform", nargs="+", choices=sorted(PLATFORMS),
                        default=["linux-x64"], help="Blender platforms to bundle wheels for "
                        "(default: linux-x64)")
    parser.add_argument("--out", type=Path, default=ROOT / "dist",
                        help="folder for the zip (default: dist/)")
    args = parser.parse_args(argv)
    print(build(args.platform, args.out))


if __name__ == "__main__":
    main()
