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
meshes name the image, and a new texture by being loaded anew. A mesh without texture
coordinates (the teddy's) gets them in its copy, so that an image maps onto it at all.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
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


def textured_mesh(obj: str | Path, image: Path | None) -> Path:
    """A copy of an OBJ mesh (a path, or a file of pybullet_data) that draws `image`, or no
    texture for None: for `createVisualShape`, which loads the material the mesh names."""
    return _textured_obj(_find(Path(obj), Path(pybullet_data.getDataPath())), image)


def _textured_obj(obj: Path, image: Path | None) -> Path:
    """A copy of the mesh whose faces all take one material: `image` (on texture coordinates
    made for it where the mesh has none), or none."""
    lines = [
        line
        for line in obj.read_text().splitlines()
        if line.split()[:1] not in (["mtllib"], ["usemtl"])
    ]
    if image is not None and not any(line.startswith("vt ") for line in lines):
        lines = _with_uvs(lines)
    if image is not None:
        picture = _write("image", image.suffix, image.read_bytes())
        # white, for the body's colour (the URDF's, or changeVisualShape's) to tint
        material = f"newmtl {MATERIAL}\nKd 1 1 1\nmap_Kd {picture.name}\n"
        library = _write(obj.stem, ".mtl", material.encode())
        lines = [f"mtllib {library.name}", f"usemtl {MATERIAL}", *lines]
    return _write(obj.stem, ".obj", "\n".join([*lines, ""]).encode())


def _with_uvs(lines: list[str]) -> list[str]:
    """The mesh's lines with texture coordinates on every face: each face projected along the
    axis its normal leans on most (a box projection), over the mesh's largest extent, so the
    image spans the whole mesh once. Where the projection turns there is a seam, which a
    stationary pattern such as fur barely shows."""
    vertices = np.array([line.split()[1:4] for line in lines if line.startswith("v ")], float)
    low = vertices.min(axis=0)
    extent = float((vertices.max(axis=0) - low).max())
    # vertex i projected along x, y and z: texture coordinates 3i + 1, 3i + 2 and 3i + 3
    projections = ((vertices - low) / extent)[:, [[1, 2], [0, 2], [0, 1]]].reshape(-1, 2)
    faces = []  # (line number, each corner's fields, each corner's vertex from 0)
    count = 0  # vertices so far: a negative index counts back from the last of them
    for number, line in enumerate(lines):
        words = line.split()
        count += words[:1] == ["v"]
        if words[:1] == ["f"]:
            fields = [word.split("/") for word in words[1:]]
            index = [int(f[0]) - 1 if int(f[0]) > 0 else count + int(f[0]) for f in fields]
            faces.append((number, fields, index))
    first = vertices[[index[:3] for _, _, index in faces]]
    normals = np.cross(first[:, 1] - first[:, 0], first[:, 2] - first[:, 0])
    out = list(lines)
    for (number, fields, index), axis in zip(
        faces, np.abs(normals).argmax(axis=1).tolist(), strict=True
    ):
        tokens = [
            "/".join([str(i + 1), str(3 * i + axis + 1), *f[2:3]])
            for f, i in zip(fields, index, strict=True)
        ]
        out[number] = " ".join(["f", *tokens])
    return [f"vt {u:.5f} {v:.5f}" for u, v in projections.tolist()] + out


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
