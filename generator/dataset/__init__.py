"""The data contract: what every stage agrees on about a sample, in one place.

    calibration.py   the SR300 cameras (intrinsics, colour extrinsic, range), the one way to scale
                     intrinsics, project / backproject
    layers.py        the render layers of one (frame, camera), mask labels, their validation
    annotation.py    `Annotation`: the fields of a sample's json, and the only producer of it
    codec.py         one sample <-> the bytes of its tar entries (keys, PNG, json, npz)
    shards.py        shard writer and readers, sidecars, manifest
    seeds.py         every seed of a build, by name
    colorspace.py    sRGB <-> linear
    readers/         other published layouts: SynthHands (read and write), EgoDexter

Nothing here imports another stage of the generator: the scene, render, compositing and pipeline
packages, training and the tracker all build on it.
"""
