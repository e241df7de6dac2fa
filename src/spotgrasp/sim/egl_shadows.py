"""The EGL renderer's shadow switch, which pybullet does not expose.

pybullet 3.2.7's EGL plugin ignores getCameraImage's `shadow` argument: its OpenGL renderer
draws a 4096 x 4096 shadow map (and its mipmaps) before every image, because the flag that
governs it, the file-level `bool useShadowMap` of GLInstancingRenderer.cpp, starts true and
nothing in the plugin clears it. On a software rasteriser that pass is most of a render's cost
(issue 25: a wrist depth image 41 -> 10 ms), and it drew shadows the scene had not asked for.
`ShadowSwitch` finds the flag in the loaded plugin through the file's ELF symbol table and sets
it before each render, so EGL draws shadows exactly when the scene's light asks, as the
TinyRenderer does.
"""

from __future__ import annotations

import ctypes
import logging
import struct
from functools import cache
from pathlib import Path

log = logging.getLogger(__name__)

FLAG_SYMBOL = b"useShadowMap"
SHT_SYMTAB = 2
STT_OBJECT = 1
ELF64_SYMBOL = struct.Struct("<IBBHQQ")  # st_name, st_info, st_other, st_shndx, st_value, st_size
ELF64_SECTION = struct.Struct("<IIQQQQIIQQ")  # sh_name .. sh_entsize


class ShadowSwitch:
    """The plugin's shadow-map flag, in this process's copy of the plugin. Valid only while the
    plugin stays loaded, that is while the `Sim` that loaded it is connected: when the last
    client using it disconnects, the plugin is unmapped, and a later load may map it elsewhere
    (a switch kept from an earlier load wrote into freed memory: a segfault, or shadows left on)."""

    def __init__(self, flag: ctypes.c_uint8):
        self._flag = flag

    @staticmethod
    def find(plugin: str) -> ShadowSwitch | None:
        """The switch of the EGL plugin loaded from `plugin`, looked up where it is mapped now,
        or None, with a warning, where the file has no such flag: renders then keep pybullet's
        shadow map, slower and shadowed."""
        path = Path(plugin).resolve()
        offset = _flag_offset(path)
        if offset is None:
            return None
        try:
            base = _load_base(path)
        except (OSError, ValueError) as error:
            log.warning(
                "EGL shadow switch not found (%s): this sim's renders draw a shadow map", error
            )
            return None
        flag = ctypes.c_uint8.from_address(base + offset)
        if flag.value not in (0, 1):
            log.warning("EGL shadow switch reads %d, not a bool: left alone", flag.value)
            return None
        return ShadowSwitch(flag)

    def set(self, shadows: bool) -> None:
        self._flag.value = int(shadows)

    @property
    def on(self) -> bool:
        return bool(self._flag.value)


@cache
def _flag_offset(path: Path) -> int | None:
    """The flag's offset in the plugin file, or None, said once, where it has none (read once
    per process: the file does not change)."""
    try:
        return _symbol_offset(path.read_bytes(), FLAG_SYMBOL)
    except (OSError, ValueError, struct.error) as error:
        log.warning("EGL shadow switch not found (%s): every render draws a shadow map", error)
        return None


def _symbol_offset(elf: bytes, name: bytes) -> int:
    """The offset from the load base of the one-byte data symbol `name` in a 64-bit
    little-endian ELF shared object's symbol table."""
    if elf[:4] != b"\x7fELF" or elf[4] != 2 or elf[5] != 1:
        raise ValueError("not a 64-bit little-endian ELF file")
    section_table, entry_size, count = struct.unpack_from("<Q10xHH", elf, 0x28)
    sections = [
        ELF64_SECTION.unpack_from(elf, section_table + i * entry_size) for i in range(count)
    ]
    for _, kind, _, _, start, size, link, _, _, symbol_size in sections:
        if kind != SHT_SYMTAB:
            continue
        names = sections[link][4]
        for at in range(start, start + size, symbol_size):
            name_at, info, _, _, value, length = ELF64_SYMBOL.unpack_from(elf, at)
            end = elf.index(b"\0", names + name_at)
            if elf[names + name_at : end] == name and info & 0xF == STT_OBJECT and length == 1:
                return value
    raise ValueError(f"no one-byte symbol {name.decode()} in the symbol table")


def mapped_span(path: Path) -> tuple[int, int] | None:
    """The address range where this process has the shared object at `path` mapped, from the
    start of its first page (file offset 0) to the end of its last (/proc/self/maps); None
    where it is not mapped."""
    start = end = None
    for line in Path("/proc/self/maps").read_text().splitlines():
        fields = line.split(maxsplit=5)
        if len(fields) == 6 and fields[5] == str(path):
            low, high = (int(address, 16) for address in fields[0].split("-"))
            if int(fields[2], 16) == 0 and start is None:
                start = low
            end = high
    return None if start is None else (start, end)


def _load_base(path: Path) -> int:
    """Where this process mapped the start of the shared object at `path`."""
    span = mapped_span(path)
    if span is None:
        raise ValueError(f"{path.name} is not mapped in this process")
    return span[0]
