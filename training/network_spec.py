"""The PFADN layer list, exactly as daemon/demosaic/pfadn/network.h declares it.

The model file stores tensors by name ("<layer>.kernel", "<layer>.bias") in the Keras
layouts: a convolution kernel is [kh, kw, in, out], the transposed-convolution kernel
[kh, kw, out, in], a bias [out]. The engine rejects a file whose tensor set or shapes
differ from this list, so this table must follow network.h.
"""
from dataclasses import dataclass

ARCHITECTURE_ID = "pfadn"
ARCHITECTURE_VERSION = 1
FEATURE_CHANNELS = 16
CUBE_CHANNELS = 4 * FEATURE_CHANNELS


@dataclass(frozen=True)
class LayerSpec:
    name: str
    kind: str  # "mosaic" | "conv" | "deconv"
    kernel: int
    in_channels: int
    out_channels: int
    relu: bool

    @property
    def kernel_name(self):
        return self.name + ".kernel"

    @property
    def bias_name(self):
        return self.name + ".bias"

    @property
    def kernel_shape(self):
        k = self.kernel
        if self.kind == "deconv":
            return (k, k, self.out_channels, self.in_channels)
        return (k, k, self.in_channels, self.out_channels)


def mosaic_layer_name(block, r, c):
    """The mosaiced conv of `block` whose output lands on row parity r, column parity c."""
    return "mconv%d.r%dc%d" % (block, r, c)


def _layers():
    F = FEATURE_CHANNELS
    out = []
    for block, cin in ((0, 1), (1, F)):
        for r in (0, 1):
            for c in (0, 1):
                out.append(LayerSpec(mosaic_layer_name(block, r, c), "mosaic", 2, cin, F, True))
    out += [
        LayerSpec("int.shrink", "conv", 1, CUBE_CHANNELS, 12, True),
        LayerSpec("int.map1", "conv", 3, 12, 12, True),
        LayerSpec("int.map2", "conv", 3, 12, 12, True),
        LayerSpec("int.map3", "conv", 3, 12, 12, True),
        LayerSpec("int.map4", "conv", 3, 12, 12, True),
        LayerSpec("int.expand", "conv", 1, 12, CUBE_CHANNELS, True),
        LayerSpec("int.deconv", "deconv", 5, CUBE_CHANNELS, 1, False),
        LayerSpec("ang.reduce", "conv", 1, CUBE_CHANNELS, 12, True),
        LayerSpec("ang.conv1", "conv", 3, 12, 12, True),
        LayerSpec("ang.conv2", "conv", 3, 12, 8, True),
        LayerSpec("ang.head_u", "conv", 5, 8, 1, False),
        LayerSpec("ang.head_v", "conv", 5, 8, 1, False),
    ]
    return tuple(out)


LAYERS = _layers()
LAYER_BY_NAME = {l.name: l for l in LAYERS}


def expected_tensors():
    """(name, shape) of every tensor a model file must hold, kernels then biases per layer."""
    out = []
    for l in LAYERS:
        out.append((l.kernel_name, l.kernel_shape))
        out.append((l.bias_name, (l.out_channels,)))
    return out
