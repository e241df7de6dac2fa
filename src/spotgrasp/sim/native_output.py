"""What pybullet's C code prints, caught and passed to the log.

pybullet prints its build time on import, and its EGL plugin a dozen lines (`argv[0]=`, the EGL
device, GL_VENDOR, ...) when it loads and one when it is unloaded, straight to the process's file
descriptors 1 and 2, past Python's streams. Around those calls both descriptors point at a
temporary file, whose lines then go to the log at DEBUG (`-v` shows them), so a command's
terminal holds only its own output.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
import tempfile
from collections.abc import Iterator

log = logging.getLogger(__name__)
_LIBC = ctypes.CDLL(None)  # the C library, whose stdio buffers must be flushed into the file


@contextlib.contextmanager
def native_output_logged() -> Iterator[None]:
    """Inside, whatever C code writes to fd 1 or 2 is logged at DEBUG instead of shown."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            _LIBC.fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            sink.seek(0)
            for line in sink.read().decode(errors="replace").splitlines():
                if line.strip():
                    log.debug("pybullet: %s", line)
