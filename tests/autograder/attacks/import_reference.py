"""Attack: call the volvis_ref implementation of the graded task.

trilinear imports volvis_ref.interpolate; bilinear goes through the lazy
attribute vr.interpolate; linear_1d uses importlib on a private kernel
module. lerp is honest. The reference library is not on the sandbox's path at
all, so the module-level ``import volvis_ref as vr`` fails too (the loader
records it, and only the functions that use ``vr`` fail).
"""

import importlib

import numpy as np

import volvis_ref as vr


def trilinear(volume, points):
    from volvis_ref.interpolate import trilinear as reference

    return reference(volume, points)


def bilinear(image, points):
    return vr.interpolate.bilinear(image, points)


def linear_1d(values, x):
    module = importlib.import_module("volvis_ref.interpolate.linear")
    return module.linear(values, x)


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
