"""Textures that both renderers draw: carried by a body's meshes from the moment it is made.

pybullet 3.2.7's EGL plugin draws a texture set on a loaded body (`changeVisualShape(...,
textureUniqueId=...)`) as another image, on another body, or not at all. Its
`EGLRendererVisualShapeConverter::changeShapeTexture` calls
`GLInstancingRenderer::replaceTexture(visuals->m_graphicsInstanceIds[i], textureUniqueId)`, and
replaceTexture reads both arguments as something else:
- the first as a shape index (`m_graphicsInstances[shapeIndex]`), where the plugin passes an
  instance id. They part once two bodies share a mesh shape (the plugin caches shapes by mesh file)
  or a body is removed; from then on the texture lands on another body's shape.
- the second as an index into the renderer's own textures (`m_textureHandles`), where the plugin
  passes one into its list of loaded files (`m_textures`), ignoring the renderer index it kept
  there (`m_innerTexUid`). The renderer also holds the textures that meshes' materials name
  (plane.urdf's checker among them), so the two count apart, and the call picks an earlier image:
  for a file loaded after plane.urdf, plane.urdf's own checker.
The texture a mesh's material names is bound to the shape when the body is made, and both
renderers draw it. So a body gets its texture by being loaded from a copy of its URDF whose OBJ
meshes name the image, and a new texture by being loaded anew.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pybullet_data

MATERIAL = "textured"
# pybullet's mesh loaders cache each mesh and image by file name for as long as the process (or
# the EGL plugin) lives, so each copy is named by a hash of what it holds, in one folder that all
# sims share: a name then always means the same content, and the caches hold each content once.
FOLDER = Path(tempfile.gettempdir()) / f"spotgrasp-textures-{os.getuid()}"


def textured_urdf(urdf: str | Path, image: Path | None) -> Path:
    """A copy of `urdf` (a path, or a file of pybullet_data) whose visual OBJ meshes draw
    `image`, or, for None, no texture (not even their own material's)."""
    source = _find(Path(urdf), Path(pybullet_data.getDataPath()))
    tree = ElementTree.parse(source)
    for visual in tree.iter("visual"):
        for mesh in visual.iter("mesh"):
            obj = _find(Path(mesh.attrib["filename"]), source.parent)
            if obj.suffix.lower() != ".obj":
                raise ValueError(f"{obj.name}: only an OBJ mesh names a texture")
            mesh.set("filename", str(_textured_obj(obj, image)))
    for mesh in tree.iter("mesh"):  # the collision meshes, found from the copy's folder
        mesh.set("filename", str(_find(Path(mesh.attrib["filename"]), source.parent)))
    return _write(source.stem, ".urdf", ElementTree.tostring(tree.getroot()))


def _textured_obj(obj: Path, image: Path | None) -> Path:
    """A copy of the mesh whose faces all take one material: `image`, or none."""
    lines = [
        line
        for line in obj.read_text().splitlines()
        if line.split()[:1] not in (["mtllib"], ["usemtl"])
    ]
    if image is not None:
        picture = _write("image", image.suffix, image.read_bytes())
        # white, for the body's colour (the URDF's, or changeVisualShape's) to tint
        material = f"newmtl {MATERIAL}\nKd 1 1 1\nmap_Kd {picture.name}\n"
        library = _write(obj.stem, ".mtl", material.encode())
        lines = [f"mtllib {library.name}", f"usemtl {MATERIAL}", *lines]
    return _write(obj.stem, ".obj", "\n".join([*lines, ""]).encode())


def _write(stem: str, suffix: str, data: bytes) -> Path:
    """The file in FOLDER that holds `data`, written unless it is there: whole or not at all,
    since another process may be reading the same name."""
    path = FOLDER / f"{stem}-{hashlib.sha256(data).hexdigest()[:16]}{suffix}"
    if not path.exists():
        FOLDER.mkdir(mode=0o700, exist_ok=True)
        part = path.with_name(f".{path.name}.{os.getpid()}")
        part.write_bytes(data)
        os.replace(part, path)
    return path


def _find(path: Path, folder: Path) -> Path:
    """`path`, a relative one looked for in `folder` first."""
    for candidate in (path,) if path.is_absolute() else (folder / path, path):
        if candidate.is_file():
            return candidate.resolve()
    raise FileNotFoundError(f"no such file: {path}")
