"""dnfkit.clean and dnfkit.Chain against `dnfkit clean` of the same build, bit for bit."""

import numpy as np
import pytest

import dnfkit
from conftest import chunks, identical, read_tsv, run_tool


def cli_clean(tool, sim_path, out, *flags):
    """The CLI's table by the chain's column names (it labels them by the signal: inner, inner_dnf, ...)."""
    run_tool(tool, "clean", sim_path, "-o", out, "--fs", 250, "-q", *flags)
    table = read_tsv(out)
    labels = list(table)
    return {column: table[labels[i]] for column, i in sorted(dnfkit.chain_columns(labels).items(), key=lambda c: c[1])}


def test_chain_columns_find_a_channel_among_many():
    labels = ["time", "Cz", "Cz_dnf", "Cz_remover", "Cz_lms", "Cz_reference", "Pz", "Pz_dnf", "Pz_remover",
              "Pz_reference", "trigger"]
    assert dnfkit.chain_columns(labels, "Pz") == {"time": 0, "trigger": 10, "signal": 6, "dnf": 7, "remover": 8,
                                                  "reference": 9}
    with pytest.raises(ValueError, match="cleaned channels Cz, Pz: name one"):
        dnfkit.chain_columns(labels)
    with pytest.raises(ValueError, match="no cleaned channel 'Fz'"):
        dnfkit.chain_columns(labels, "Fz")
    # One channel: the reference under its own label, the one no role claims.
    one = ["time", "Cz", "Cz_dnf", "Cz_remover", "trigger", "Ring"]
    assert dnfkit.chain_columns(one)["reference"] == 5


@pytest.mark.parametrize(
    "flags, settings",
    [
        ((), {}),
        (("--float",), {"float": True}),
        (("--taps", 30, "--layers", 4, "--mains", 60, "--baselines", "lms,laplace", "--eta", 0.02),
         {"taps": 30, "layers": 4, "mains": 60.0, "lms": True, "nlms": False, "laplace": True, "learning_rate": 0.02}),
        (("--no-prefilter", "--baselines", "none", "--linear-rate", 0.1),
         {"prefilter": {"enabled": False}, "baselines": {"lms": False, "nlms": False, "laplace": False},
          "dnf": {"linear_rate": 0.1}}),
    ],
    ids=["defaults", "float", "settings", "sections"],
)
def test_clean_equals_the_cli_bit_for_bit(tool, sim, tmp_path, flags, settings):
    path, rec = sim
    expected = cli_clean(tool, path, tmp_path / "out.tsv", *flags)
    got = dnfkit.clean(rec["inner"], rec["outer"], 250.0, rec["trigger"], **settings)
    assert list(got) == list(expected)  # the same columns in the same order
    for name in expected:
        assert identical(got[name], expected[name]), name
    assert got.delay == dnfkit.resolve_settings(250.0, **settings)["dnf.delay"]


def test_weight_distances_equal_the_cli(tool, sim, tmp_path):
    path, rec = sim
    run_tool(tool, "clean", path, "-o", tmp_path / "o.tsv", "--fs", 250, "-q", "--weight-distances", tmp_path / "w.tsv")
    expected = read_tsv(tmp_path / "w.tsv")
    got = dnfkit.clean(rec["inner"], rec["outer"], 250.0, rec["trigger"])
    assert identical(got.distance_times, expected["time"])
    for layer in range(got.distances.shape[0]):
        assert identical(got.distances[layer], expected[f"layer{layer + 1}"])


@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_chunked_runs_equal_one_run(sim, single):
    _, rec = sim
    n = 4000
    s, r, t = rec["inner"][:n], rec["outer"][:n], rec["trigger"][:n]
    whole = dnfkit.Chain(250.0, float=single).run(s, r, t)
    for sizes in ([1], [32], [1024], [1, 7, 100, 3, 999]):
        chain = dnfkit.Chain(250.0, float=single)
        parts = [chain.run(s[sl], r[sl], t[sl]) for sl in chunks(n, sizes)]
        assert chain.samples == n
        for name in whole:
            assert identical(np.concatenate([p[name] for p in parts]), whole[name]), (sizes, name)
        assert identical(np.concatenate([p.distance_times for p in parts]), whole.distance_times)
        assert identical(np.concatenate([p.distances for p in parts], axis=1), whole.distances)


def test_saved_chains_are_the_clis(tool, sim, tmp_path):
    path, rec = sim
    # The same trained chain saved by both sides is the same file.
    run_tool(tool, "clean", path, "-o", tmp_path / "a.tsv", "--fs", 250, "-q", "--taps", 40, "--save-chain", tmp_path / "cli.toml")
    chain = dnfkit.Chain(250.0, taps=40)
    chain.run(rec["inner"], rec["outer"], rec["trigger"])
    chain.save(tmp_path / "py.toml")
    assert (tmp_path / "py.toml").read_text() == (tmp_path / "cli.toml").read_text()
    # Continuing from it: the CLI's --load-chain and Chain.load / clean(load_chain=...).
    expected = cli_clean(tool, path, tmp_path / "b.tsv", "--load-chain", tmp_path / "cli.toml")
    loaded = dnfkit.Chain.load(tmp_path / "py.toml")
    assert loaded.settings == chain.settings and loaded.delay == chain.delay == 40 // 2
    got = loaded.run(rec["inner"], rec["outer"], rec["trigger"])
    again = dnfkit.clean(rec["inner"], rec["outer"], 250.0, rec["trigger"], load_chain=str(tmp_path / "cli.toml"), taps=40)
    for name in expected:
        assert identical(got[name], expected[name]), name
        assert identical(again[name], expected[name]), name


def test_config_files_apply_under_keywords(tool, sim, tmp_path):
    path, rec = sim
    config = tmp_path / "c.toml"
    config.write_text("[dnf]\ntaps = 30\nlearning_rate = 0.05\n[prefilter]\nmains = 60.0\n")
    expected = cli_clean(tool, path, tmp_path / "o.tsv", "--config", config, "--taps", 20)
    got = dnfkit.clean(rec["inner"], rec["outer"], 250.0, rec["trigger"], config=str(config), taps=20)
    for name in expected:
        assert identical(got[name], expected[name]), name


def test_settings_round_trip_and_result_extras(sim):
    _, rec = sim
    chain = dnfkit.Chain(250.0, taps=24, mains=60.0)
    s = chain.settings
    assert s["dnf.taps"] == 24 and s["prefilter.mains"] == 60.0 and s["dnf.delay"] == 12
    assert dnfkit.Chain(250.0, **s).settings == s
    assert {f"{d['section']}.{d['key']}" for d in dnfkit.chain_schema()} == set(s)
    res = chain.run(rec["inner"][:2000], rec["outer"][:2000], rec["trigger"][:2000])
    table = res.to_structured()
    assert table.dtype.names == tuple(res)
    assert identical(table["dnf"], res["dnf"])
    assert res.guard is not None and isinstance(res.guard["signal_band_snr_db"], float)
    # The capped reading said in words, the measured one as a figure (issue 35).
    snr = res.guard["signal_band_snr"]
    assert snr in ("no noise found yet", "noise everywhere: estimate capped") or snr == f"{res.guard['signal_band_snr_db']:+.1f} dB"
    assert res.signal_loss is res.guard["warning"] and res.guard["summary"].startswith("Do-no-harm guard")
    # Events: rows where the delayed trigger rises through 0.5.
    t = res["trigger"]
    rising = np.flatnonzero((t > 0.5) & (np.concatenate([[0.0], t[:-1]]) <= 0.5))
    assert np.array_equal(res.events, rising)


def test_help_shows_the_signatures_and_keys():
    assert "taps" in dnfkit.clean.__doc__ and "reference_highpass" in dnfkit.clean.__doc__
    assert "learning_rate" in dnfkit.Chain.__doc__
    assert "filter" in dnfkit.DeepNeuronalFilter.filter.__doc__
    for name in dnfkit.__all__:
        assert getattr(dnfkit, name).__doc__, name


def test_the_stubs_cover_the_package():
    import ast
    from pathlib import Path

    tree = ast.parse((Path(dnfkit.__file__).parent / "__init__.pyi").read_text())
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target] if isinstance(t, ast.Name)}
    assert set(dnfkit.__all__) <= names, set(dnfkit.__all__) - names
    stub = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "DeepNeuronalFilter")
    init = next(n for n in stub.body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    # fs, then the chain's settings as keywords (their names: dnfkit.chain_schema()).
    assert [a.arg for a in init.args.args] == ["self", "fs"] and init.args.kwarg.arg == "settings"
    members = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
    assert {"fs", "config", "filter", "save", "load"} <= members


def test_several_references_and_the_registry_equal_the_cli(tool, tmp_path):
    """A chain of two references (a list or a 2 x n array) and the regression baseline, each as
    `dnfkit clean --reference-column 3,5 --baselines lms,regression` computes them."""
    path = tmp_path / "two.tsv"
    run_tool(tool, "sim", "--electrodes", 2, "--seconds", 20, "-o", path)
    rec = read_tsv(path)
    expected = cli_clean(tool, path, tmp_path / "k.tsv", "--signal-column", 2, "--reference-column", "3,5",
                         "--trigger-column", 0, "--baselines", "lms,regression", "--regression-seconds", 4)
    settings = {"lms": True, "nlms": False, "laplace": False, "regression": True, "regression_seconds": 4.0}
    refs = [rec["outer1"], rec["outer2"]]
    for given in (refs, np.stack(refs)):
        got = dnfkit.clean(rec["inner1"], given, 250.0, **settings)
        assert list(got) == list(expected)
        for name in expected:
            assert identical(got[name], expected[name]), name
    chain = dnfkit.Chain(250.0, references=2, **settings)
    assert chain.references == 2
    with pytest.raises(ValueError, match=r"1 reference\(s\) given to a chain of 2"):
        chain.run(rec["inner1"], rec["outer1"])
    # The package's lists follow the registry: every baseline's columns, in order.
    assert dnfkit.baselines == ("lms", "nlms", "laplace", "regression")
    assert dnfkit.output_columns == ("time", "signal", "dnf", "remover", *dnfkit.baselines, "trigger", "reference")
