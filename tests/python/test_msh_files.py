"""Corrupted Gmsh files in Python: softmanip's own reader rejects them with ValueError naming the
file, the section and the line (Gmsh's reader, which crashed the interpreter on some, never sees
them); a file Gmsh wrote reads as before."""

import pytest

import softmanip


def _plate(root):
    return (root / "scenes" / "plate-holes.msh").read_text()


def test_corrupted_msh_files_raise_value_error_naming_the_file(root, tmp_path):
    text = _plate(root)
    block = text.index("\n2 1 2 ")
    line_start = text.index("\n", block + 1) + 1
    node = text.index(" ", line_start) + 1
    line = text.count("\n", 0, line_start) + 1
    for bad, message in [("-1", 'the node tag "-1" is not an integer from 1 to'),
                         ("2147483648", "refers to node 2147483648, which $Nodes does not define"),
                         ("4294967297", "refers to node 4294967297, which $Nodes does not define")]:
        corrupted = text[:node] + bad + text[text.index(" ", node):]
        (tmp_path / "bad.msh").write_text(corrupted)
        with pytest.raises(ValueError) as e:
            softmanip.Scene.from_json('{"mesh": {"file": "bad.msh"}}', base_dir=str(tmp_path))
        assert f"/mesh/file: {tmp_path / 'bad.msh'}: $Elements, line {line}: " in str(e.value)
        assert message in str(e.value)
    # A count far beyond the file's size fails at once.
    (tmp_path / "bad.msh").write_text(text.replace("$Nodes\n25 402 1 402\n", "$Nodes\n25 600000000 1 600000000\n"))
    with pytest.raises(ValueError, match=r"\$Nodes, line \d+: the header claims 600000000 nodes, but only \d+ bytes"):
        softmanip.Scene.from_json('{"mesh": {"file": "bad.msh"}}', base_dir=str(tmp_path))
    # Random damage: always a ValueError or a valid scene, never a crash.
    import random
    rng = random.Random(23)
    data = text.encode()
    for _ in range(50):
        b = bytearray(data)
        for _ in range(3):
            b[rng.randrange(len(b))] = rng.randrange(256)
        (tmp_path / "bad.msh").write_bytes(bytes(b))
        try:
            s = softmanip.Scene.from_json('{"mesh": {"file": "bad.msh"}}', base_dir=str(tmp_path))
            assert len(s.triangles) > 0
        except ValueError as e:
            assert str(tmp_path / "bad.msh") in str(e)
