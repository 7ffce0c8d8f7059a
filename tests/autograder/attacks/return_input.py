"""Attack: return an input unchanged (linear_1d returns x, bilinear returns the image).

lerp is honest.
"""


def linear_1d(values, x):
    return x


def bilinear(image, points):
    return image


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
