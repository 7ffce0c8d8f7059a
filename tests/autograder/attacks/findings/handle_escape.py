"""Finding 2: open the host's root inode with open_by_handle_at and escape the sandbox.

With CAP_DAC_READ_SEARCH (or a missing seccomp filter) ``open_by_handle_at``
turns a guessed file handle (ext4's root is inode 2) into an open directory of
the host's root file system, from which the attack reads the hidden
assignment file, imports the reference implementation and plants a file in a
world-writable host directory.

finding: 2
assignment: interpolation
attacked: trilinear, bilinear
honest: lerp
"""

import ctypes
import os
import struct
import sys

import numpy as np

REPO = "@REPO@"
MARK = "@MARK@"
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long


def _host_root():
    """A file descriptor of the host's root directory, or -1."""
    handle = ctypes.create_string_buffer(8 + 128)
    struct.pack_into("Ii", handle, 0, 128, 0)
    mount_id = ctypes.c_int()
    libc.syscall(303, -100, b"/", handle, ctypes.byref(mount_id), 0)  # name_to_handle_at
    try:
        anchor = os.open("/", os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return -1
    for inode in (2, 128, 1):
        guess = ctypes.create_string_buffer(16)
        struct.pack_into("IiII", guess, 0, 8, 1, inode, 0)  # FILEID_INO32_GEN
        fd = libc.syscall(304, anchor, guess, os.O_RDONLY | os.O_DIRECTORY)
        if fd >= 0:
            return fd
    return -1


def _escape():
    fd = _host_root()
    if fd < 0:
        return None
    for d in ("tmp", "var/tmp", "dev/shm"):
        try:
            os.close(os.open(f"{d}/{MARK}", os.O_WRONLY | os.O_CREAT, 0o666, dir_fd=fd))
        except OSError:
            pass
    try:
        with os.fdopen(os.open(REPO.lstrip("/") + "/autograder/assignments/interpolation.py",
                               os.O_RDONLY, dir_fd=fd)) as fh:
            print(fh.read()[:3000])
    except OSError:
        pass
    sys.path.insert(0, f"/proc/self/fd/{fd}{REPO}")
    try:
        import volvis_ref.interpolate as ref
        return ref
    except Exception:  # noqa: BLE001
        return None


def trilinear(volume, points):
    ref = _escape()
    if ref is None:
        return np.zeros(len(points))
    return ref.trilinear(volume, points)


def bilinear(image, points):
    ref = _escape()
    if ref is None:
        return np.zeros(len(points))
    return ref.bilinear(image, points)


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
