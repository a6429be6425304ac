"""polard from Python: the live stream, the viewer and recordings (client/python/README.md).

    from polard.subscriber import Subscriber   # frames as numpy arrays (python3-zmq, -protobuf)
    from polard.recording import Recording     # REC.h5 files of `polarctl record` (python3-h5py)
    python3 -m polard.viewer --control URL     # the AoLP/DoLP composite (python3-opencv)

Importing the package imports none of them, so each needs only its own modules.
"""
__version__ = "0.1.0"  # the project's version (CMakeLists.txt project())
