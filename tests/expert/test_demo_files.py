"""Demo files that cannot be used fail before any simulator or output exists (no sim needed)."""

import numpy as np


def test_a_file_without_demos_is_refused_by_replay_and_extract(tmp_path, capsys):
    import h5py

    from glovla.cli import main

    empty = tmp_path / "empty.hdf5"
    with h5py.File(empty, "w") as f:
        f.create_group("data").attrs["task"] = "ketchup"
    assert main(["demos", "replay", str(empty)]) == 2
    assert "no demos" in capsys.readouterr().err
    assert main(["extract", "--demos", str(empty), "--out", str(tmp_path / "clips")]) == 2
    assert "nothing to extract" in capsys.readouterr().err
    assert not (tmp_path / "clips").exists()


def test_a_demo_without_actions_is_named_by_every_command(tmp_path, capsys):
    import h5py

    from glovla.cli import main

    path = tmp_path / "noact.hdf5"
    with h5py.File(path, "w") as f:
        d = f.create_group("data")
        d.attrs["task"] = "ketchup"
        d.create_group("demo_0").create_dataset("states", data=np.zeros((5, 10)))
    for argv in (["demos", "info", str(path)], ["demos", "replay", str(path)],
                 ["extract", "--demos", str(path), "--out", str(tmp_path / "c")]):
        assert main(argv) == 2
        assert "demo_0/actions: missing key" in capsys.readouterr().err, argv
