"""dnfkit.DeepNeuronalFilter: the DNF of `dnfkit clean --no-prefilter`, streaming, saved and loaded."""

import pickle
import threading
import time

import numpy as np
import pytest

import dnfkit
from conftest import chunks, identical, read_tsv, run_tool


@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_dnf_equals_the_clis_dnf_column(tool, sim, tmp_path, single):
    path, rec = sim
    flags = ["--no-prefilter", "--baselines", "none", "--taps", 40, "--layers", 4] + (["--float"] if single else [])
    run_tool(tool, "clean", path, "-o", tmp_path / "o.tsv", "--fs", 250, "-q", *flags)
    table = read_tsv(tmp_path / "o.tsv")
    labels = list(table)
    expected = {column: table[labels[i]] for column, i in dnfkit.chain_columns(labels).items()}
    # The chain's settings, as the command line gives them ...
    g = dnfkit.DeepNeuronalFilter(250.0, enabled=False, taps=40, layers=4, float=single)
    # ... and spelled out as the [dnf] keys it resolves to, in their units (seconds).
    f = dnfkit.DeepNeuronalFilter(250.0, dnf=dict(taps=40, layers=4, warmup=40, power_seconds=10.0, burst_exponent=3.0,
                                                  burst_seconds=1.0, float=single))
    assert f.config == g.config
    out = f.filter(rec["inner"], rec["outer"])
    assert identical(out, expected["dnf"])
    assert identical(f.remover, expected["remover"])
    assert identical(f.delayed_signal, expected["signal"])
    assert f.delay == 20 and f.float == single and f.samples == len(out)


def test_weight_distances_follow_the_clis(tool, sim, tmp_path):
    path, rec = sim
    run_tool(tool, "clean", path, "-o", tmp_path / "o.tsv", "--fs", 250, "-q", "--no-prefilter", "--baselines", "none",
             "--weight-distances", tmp_path / "w.tsv")
    expected = read_tsv(tmp_path / "w.tsv")
    f = dnfkit.DeepNeuronalFilter(250.0, enabled=False)
    done = 0
    for row in (0, 40, 399):  # the CLI samples after sample 25 * row
        upto = 25 * row + 1
        f.filter(rec["inner"][done:upto], rec["outer"][done:upto])
        done = upto
        d = f.weight_distances()
        assert len(d) == 3
        for layer in range(3):
            assert d[layer] == expected[f"layer{layer + 1}"][row]


@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_chunked_filtering_equals_one_call(sim, single):
    _, rec = sim
    n = 5000
    s, r = rec["inner"][:n], rec["outer"][:n]
    whole = dnfkit.DeepNeuronalFilter(250.0, taps=30, warmup=100, float=single)
    y = whole.filter(s, r)
    for sizes in ([1], [32], [1024], [5, 1, 333]):
        f = dnfkit.DeepNeuronalFilter(250.0, taps=30, warmup=100, float=single)
        out, rem = [], []
        for sl in chunks(n, sizes):
            out.append(f.filter(s[sl], r[sl]))
            rem.append(f.remover)
        assert identical(np.concatenate(out), y), sizes
        assert identical(np.concatenate(rem), whole.remover), sizes
        assert np.array_equal(f.weight_distances(), whole.weight_distances())


@pytest.mark.parametrize("single", [False, True], ids=["double", "float"])
def test_save_load_and_pickle_resume_exactly(sim, tmp_path, single):
    _, rec = sim
    s, r = rec["inner"][:6000], rec["outer"][:6000]
    whole = dnfkit.DeepNeuronalFilter(250.0, taps=20, float=single)
    y = whole.filter(s, r)
    first = dnfkit.DeepNeuronalFilter(250.0, taps=20, float=single)
    a = first.filter(s[:3000], r[:3000])
    first.save(tmp_path / "dnf.txt")
    loaded = dnfkit.DeepNeuronalFilter.load(str(tmp_path / "dnf.txt"), 250.0, float=single)
    assert np.array_equal(loaded.weight_distances(), first.weight_distances())
    copy = pickle.loads(pickle.dumps(first))
    b = first.filter(s[3000:], r[3000:])
    assert identical(np.concatenate([a, b]), y)
    # The file holds weights and settings, not the delay lines: a loaded filter continues from rest.
    c = loaded.filter(s[3000:], r[3000:])
    assert loaded.config == first.config and np.all(np.isfinite(c))
    assert identical(copy.filter(s[3000:], r[3000:]), c)


def test_config_rebuilds_the_filter():
    f = dnfkit.DeepNeuronalFilter(250.0, taps=12, layers=2, delay=3, activation="relu", random_output_weights=True, seed=9)
    g = dnfkit.DeepNeuronalFilter(f.fs, **f.config)
    assert g.config == f.config and f.layer_sizes == [12, 1] and f.delay == 3
    x = np.random.default_rng(1).standard_normal((2, 500))
    assert identical(f.filter(x[0], x[1]), g.filter(x[0], x[1]))


def test_its_settings_are_the_chains_in_the_chains_units():
    """One name and one unit per setting: the DNF's keys are the chain's [dnf] keys, seconds and all."""
    settings = dict(taps=30, power_seconds=4.0, burst_seconds=0.5, random_output_weights=True, linear_rate=0.1)
    f = dnfkit.DeepNeuronalFilter(500.0, **settings)
    chain = dnfkit.Chain(500.0, **settings)
    assert f.config == {k[len("dnf."):]: v for k, v in chain.settings.items() if k.startswith("dnf.")}
    assert f.config["power_seconds"] == 4.0 and f.config["burst_seconds"] == 0.5
    assert [s["key"] for s in dnfkit.chain_schema() if s["section"] == "dnf"] == list(f.config)
    with pytest.raises(TypeError, match="power_time_constant"):
        dnfkit.DeepNeuronalFilter(500.0, power_time_constant=2000.0)
    # Saved and loaded at another rate, the same samples are other seconds.
    loaded = pickle.loads(pickle.dumps(f))
    assert loaded.config == f.config and loaded.fs == 500.0


def test_learn_false_leaves_the_weights():
    x = np.random.default_rng(2).standard_normal((2, 800))
    f = dnfkit.DeepNeuronalFilter(250.0, taps=10, random_output_weights=True)
    f.filter(x[0], x[1], learn=False)
    assert np.all(f.weight_distances() == 0)


def calls_that_run_cpp_long():
    x = np.random.default_rng(3).standard_normal((2, 60000))
    dnf = dnfkit.DeepNeuronalFilter(250.0, taps=100, layers=4)
    chain = dnfkit.Chain(250.0)
    return {"DeepNeuronalFilter.filter": lambda: dnf.filter(x[0], x[1]),
            "Chain.run": lambda: chain.run(x[0], x[1])}


@pytest.mark.parametrize("name", ["DeepNeuronalFilter.filter", "Chain.run"])
def test_the_gil_is_released_while_cpp_runs(name):
    call = calls_that_run_cpp_long()[name]
    window = {}
    running = threading.Event()

    def work():
        running.set()
        window["start"] = time.perf_counter()
        call()
        window["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    t.start()
    running.wait()
    stamps = []
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    start, end = window["start"], window["end"]
    assert end - start > 0.02, "the call is too short to tell"
    # With the GIL held by the call, this thread could run only in switch-interval slices once
    # the C++ loop has returned (a loop that merely counted ticks passes even then); with it
    # released, it runs from the call's start on.
    first_half = [s for s in stamps if start < s < start + 0.5 * (end - start)]
    assert first_half, (name, end - start, len(stamps))
