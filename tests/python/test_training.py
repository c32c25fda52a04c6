"""The training code of the dnn plugin's encoder (plugins/dnn/training).

Without PyTorch: the graph contract (the sidecar the C++ plugin reads), the reference
post-processing (known answers) and the training pairs (drawn from the bundled brighton map).
With PyTorch (`make train-deps`): one step of each objective and an export whose ONNX OpenCV DNN
reproduces; skipped, with the reason printed, where PyTorch is absent.
"""

import sys

import numpy as np
import pytest

from conftest import SOURCE_DIR

sys.path.insert(0, str(SOURCE_DIR / "plugins" / "dnn" / "training"))

import contract  # noqa: E402
import data  # noqa: E402
import postprocess  # noqa: E402

MODELS = SOURCE_DIR / "plugins" / "dnn" / "models"
NO_TORCH = "PyTorch is not installed (make train-deps installs it): training and export untested"


def test_sidecar_fields_are_the_committed_models():
    for name in ("glvl_joint", "glvl_separate"):
        committed = contract.read_sidecar(MODELS / f"{name}.yaml")
        assert contract.sidecar_fields(name, committed["gem_p"], 64, 256) == committed


def test_sidecar_round_trip(tmp_path):
    fields = contract.sidecar_fields("m", 2.5, 32, 128)
    path = tmp_path / "m.yaml"
    contract.write_sidecar(path, fields, "a model\nof two lines")
    text = path.read_text()
    assert text.startswith("# a model\n# of two lines\nmodel: m\n")
    assert contract.read_sidecar(path) == fields
    assert fields["cell"] == contract.CELL == 8


def test_postprocess_known_answer():
    # One cell, (row 1, col 2), is sure of its position 29 (row 3, col 5 within the cell): the
    # pixel (2 * 8 + 5, 1 * 8 + 3); every other cell puts its mass on the dustbin.
    h, w, dims = 3, 4, 4
    semi = np.zeros((65, h, w), np.float32)
    semi[64] = 10
    semi[29, 1, 2] = 20
    # Cell (i, j)'s descriptor: unit vector i + j (mod 4), before the dense normalisation scales
    # it (a factor of 3, undone by it).
    desc = np.zeros((dims, h, w), np.float32)
    for i in range(h):
        for j in range(w):
            desc[(i + j) % dims, i, j] = 3
    kps, descs = postprocess.postprocess(semi, desc)
    assert kps.shape == (1, 3) and descs.shape == (1, dims)
    assert (kps[0, 0], kps[0, 1]) == (21, 11)
    assert kps[0, 2] == pytest.approx(1 / (1 + np.exp(-10) + 63 * np.exp(-20)), rel=1e-6)
    # At ((21 + 0.5) / 8 - 0.5, (11 + 0.5) / 8 - 0.5) = (2.1875, 0.9375) of the cell grid: cells
    # (0, 2), (0, 3), (1, 2), (1, 3), weighted (1 - ax)(1 - ay), ax (1 - ay), (1 - ax) ay, ax ay.
    ax, ay = 0.1875, 0.9375
    expected = np.zeros(dims)
    expected[2] += (1 - ax) * (1 - ay)
    expected[3] += ax * (1 - ay) + (1 - ax) * ay
    expected[0] += ax * ay
    np.testing.assert_allclose(descs[0], expected / np.linalg.norm(expected), atol=1e-6)
    # Below the threshold: nothing.
    assert len(postprocess.postprocess(semi, desc, threshold=0.99999)[0]) == 0


def test_gem_known_answer():
    # A 2-channel map: channel 0 constant 2, channel 1 zero (clamped at GEM_EPS).
    global_map = np.zeros((2, 3, 3), np.float32)
    global_map[0] = 2
    g = postprocess.gem(global_map, 3.0)
    np.testing.assert_allclose(g, [1, contract.GEM_EPS / 2], rtol=1e-4, atol=1e-9)


def test_training_pair_labels_agree_under_the_homography(tmp_path):
    maps = data.open_maps(str(tmp_path), tiles=[], brighton=True)
    sample = data.make_sample(np.random.default_rng(3), maps, [1.0])
    side, cells = data.PATCH, data.PATCH // contract.CELL
    assert sample["patch"].shape == sample["view"].shape == (side, side)
    assert sample["lab_p"].shape == sample["lab_v"].shape == (cells, cells)
    assert sample["vvalid"].mean() >= 0.85
    assert sample["meta"][0] == 0 and sample["meta"][3] == pytest.approx(sample["meta_view"][3])

    def points(labels):
        i, j = np.nonzero(labels != 64)
        position = labels[i, j].astype(int)
        cell = contract.CELL
        return np.stack([j * cell + position % cell, i * cell + position // cell], 1).astype(float)

    in_patch, in_view = points(sample["lab_p"]), points(sample["lab_v"])
    assert len(in_patch) == len(in_view) > 10
    # Each patch label, warped into the view, lands on a view label (both rounded to pixels).
    h = sample["H"].astype(float)
    warped = np.c_[in_patch, np.ones(len(in_patch))] @ h.T
    warped = warped[:, :2] / warped[:, 2:]
    nearest = np.sqrt(((warped[:, None] - in_view[None]) ** 2).sum(-1)).min(1)
    assert nearest.max() < 2.0


def test_data_without_the_shared_folder_names_it(tmp_path):
    with pytest.raises(SystemExit, match="no turku tile set at .*pass --data or set GLVL_DATA"):
        data.open_maps(str(tmp_path), data_dir=str(tmp_path / "nowhere"))


def test_one_training_step_and_export(tmp_path):
    torch = pytest.importorskip("torch", reason=NO_TORCH)
    import export
    import model
    import train

    torch.manual_seed(0)
    net = model.build_model(pretrained=False).train()
    rng = np.random.default_rng(0)
    n, side, cells = 2, data.PATCH, data.PATCH // contract.CELL

    def images():
        return torch.from_numpy(rng.random((n, 1, side, side), np.float32))

    # Two samples 1 km apart on map 0, each view showing its own patch.
    meta = torch.tensor([[0, 100, 100, 96], [0, 1100, 100, 96]], dtype=torch.float32)
    batch = dict(patch=images(), view=images(), nbr=images(),
                 vvalid=torch.ones(n, side, side, dtype=torch.uint8),
                 H=torch.eye(3).repeat(n, 1, 1),
                 lab_p=torch.from_numpy(rng.integers(0, 65, (n, cells, cells))).long(),
                 lab_v=torch.from_numpy(rng.integers(0, 65, (n, cells, cells))).long(),
                 meta=meta, meta_view=meta.clone(), meta_nbr=meta + torch.tensor([0, 60, 0, 0]))
    for objective in (train.retrieval_losses, train.local_losses):
        loss, parts = objective(net, batch)
        assert torch.isfinite(loss) and all(np.isfinite(v) for v in parts.values())
        net.zero_grad()
        loss.backward()
        assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters())
    net.eval()
    info = export.export(net, "smoke", str(tmp_path / "models"), str(tmp_path / "refs"),
                         log=lambda message: None)
    assert max(info["diffs"].values()) < contract.TOLERANCE / 5
    sidecar = contract.read_sidecar(tmp_path / "models" / "smoke.yaml")
    assert sidecar == contract.sidecar_fields("smoke", info["gem_p"], 64, 256)
    assert (tmp_path / "refs" / "smoke_reference.yml.gz").stat().st_size > 0
