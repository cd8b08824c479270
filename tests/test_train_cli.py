"""`gesturefsm train` refuses what it can before reading any data, and never loses a trained model."""

import json
import shutil

import pytest

from gesturefsm.cli import main


@pytest.fixture(scope="module")
def mini(data_dir, tmp_path_factory):
    """Swipes up and down of SHREC'17 subjects 2 and 3 (two essais each), and a kNN and a net on them."""
    src, root = data_dir / "shrec17", tmp_path_factory.mktemp("mini") / "shrec"
    keep = []
    for line in (src / "train_gestures.txt").read_text().splitlines():
        g, f, s, e = map(int, line.split()[:4])
        if g in (9, 10) and s in (2, 3) and e <= 2:
            rel = f"gesture_{g}/finger_{f}/subject_{s}/essai_{e}/skeletons_world.txt"
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(src / rel, root / rel)
            keep.append(line)
    (root / "train_gestures.txt").write_text("\n".join(keep) + "\n")
    knn, net = root.parent / "knn", root.parent / "net"
    assert main(["train", "dynamic", "--data", str(root), "--out", str(knn), "--json"]) == 0
    args = ["train", "dynamic", "--data", str(root), "--method", "net", "--epochs", "1", "--out", str(net)]
    assert main([*args, "--json"]) == 0
    return root, knn, net


def test_a_misspelt_method_is_refused_with_the_closest_before_the_data_is_read(mini, tmp_path, capsys):
    root, _, _ = mini
    capsys.readouterr()
    assert main(["train", "dynamic", "--data", str(root), "--method", "nett", "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err == (
        "--method: unknown method 'nett'; did you mean 'net'? (known: knn, sample, promp-mean, promp, net, ensemble)\n"
    )


def test_fine_tuning_keeps_the_starting_nets_shape_and_says_so(mini, tmp_path, capsys):
    root, knn, net = mini
    base = ["train", "dynamic", "--data", str(root), "--method", "net", "--epochs", "1"]
    capsys.readouterr()
    assert main([*base, "--init", str(net), "--pose", "--out", str(tmp_path / "p")]) == 2
    assert capsys.readouterr().err == (
        f"--pose: the net in {net} has no pose stream, and fine-tuning keeps its shape: "
        "train without --init, or start from a net trained with --pose\n"
    )
    assert main([*base, "--init", str(knn), "--out", str(tmp_path / "k")]) == 2
    assert capsys.readouterr().err == f"--init: {knn} is a knn model, not a landmark network\n"  # no data read
    assert not (tmp_path / "p").exists() and not (tmp_path / "k").exists()


def test_a_trained_model_is_never_replaced_unasked(mini, tmp_path, capsys):
    root, knn, _ = mini
    before = (knn / "card.json").read_bytes()
    args = ["train", "dynamic", "--data", str(root), "--out", str(knn)]
    capsys.readouterr()
    assert main(args) == 2
    assert capsys.readouterr().err == f"--out: {knn} holds a model already; --overwrite replaces it\n"
    assert (knn / "card.json").read_bytes() == before
    (tmp_path / "a_file").write_text("mine\n")
    assert main(["train", "dynamic", "--data", str(root), "--out", str(tmp_path / "a_file")]) == 2
    assert capsys.readouterr().err == f"--out: {tmp_path / 'a_file'} is a file; a model is a folder\n"
    assert (tmp_path / "a_file").read_text() == "mine\n"
    again = tmp_path / "again"
    shutil.copytree(knn, again)
    assert main(["train", "dynamic", "--data", str(root), "--out", str(again), "--overwrite", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["out"] == str(again)
