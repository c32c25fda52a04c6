"""The graph contract between the trained GLVL encoder and the C++ dnn plugin, in one place.

The C++ side reads these from the model's sidecar (`<model>.yaml`, written by `write_sidecar`) and
`plugins/dnn/README.md` describes them; `postprocess.py` is the Python twin of the plugin's
post-processing that the reference files are made with. No PyTorch here, so the data generation
and the reference post-processing import it without PyTorch.
"""

import yaml

# The local heads' stride: one semi/desc cell per CELL x CELL pixels (65 = CELL^2 + 1 channels).
CELL = 8
# Input sides must be a multiple of this (the retrieval branch's stride).
INPUT_MULTIPLE = 16
# The ONNX input is gray / 255.
INPUT_SCALE = 1 / 255.0
# GeM clamps the global map at this value before the power (the C++ retriever must match).
GEM_EPS = 1e-6
# Detection: a 9 x 9 max filter (radius 4) and this probability threshold. The trained heads are
# not peaky: about any 9 x 9 local maximum passes, ranked by probability.
NMS_RADIUS = 4
DETECTION_THRESHOLD = 0.002
# Keypoints of the reference files (tests/dnn/data/<model>_reference.yml.gz).
MAX_FEATURES = 500
# Largest absolute difference allowed between cv2.dnn / C++ and PyTorch raw outputs.
TOLERANCE = 1e-3


def sidecar_fields(name, gem_p, descriptor_dim, global_dim):
    """The sidecar's keys and values, in the order the plugin's README lists them."""
    return {"model": name, "onnx": f"{name}.onnx", "input_scale": INPUT_SCALE,
            "input_multiple": INPUT_MULTIPLE, "cell": CELL, "semi": "semi", "desc": "desc",
            "heatmap": "", "global": "global", "gem_p": round(float(gem_p), 6),
            "descriptor_dim": int(descriptor_dim), "global_dim": int(global_dim),
            "detection_threshold": DETECTION_THRESHOLD, "nms_radius": NMS_RADIUS,
            "descriptor_sampling": "bilinear", "normalize_dense": True}

def write_sidecar(path, fields, comment):
    """The sidecar: `comment` (lines, each written as a YAML comment), then `fields`."""
    with open(path, "w") as f:
        for line in comment.strip().splitlines():
            f.write(f"# {line}".rstrip() + "\n")
        yaml.safe_dump(fields, f, sort_keys=False, default_flow_style=False)


def read_sidecar(path):
    with open(path) as f:
        return yaml.safe_load(f)
