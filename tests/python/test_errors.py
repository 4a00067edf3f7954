"""Every bad input gives its error: TypeError for a wrong type, ValueError for a wrong value,
with the C++ side's message; NaN as the library's policy says."""

import numpy as np
import pytest

import dnfkit

X = np.linspace(-1.0, 1.0, 600)
R = np.cos(np.arange(600) * 0.1)


def test_wrong_dtypes_are_type_errors():
    f = dnfkit.DeepNeuronalFilter(250.0, taps=10)
    with pytest.raises(TypeError, match=r"^signal: expected a float64 array, got int64$"):
        f.filter(np.arange(10), np.zeros(10))
    with pytest.raises(TypeError, match=r"^reference: expected a float64 array, got float32$"):
        f.filter(np.zeros(10), np.zeros(10, np.float32))
    with pytest.raises(TypeError, match=r"^signal: expected a float64 array, got complex128$"):
        dnfkit.clean(np.zeros(10, complex), np.zeros(10), 250.0)
    with pytest.raises(TypeError, match=r"^signal: expected a float64 array, got None$"):
        f.filter(None, np.zeros(3))
    with pytest.raises(TypeError, match=r"^x: expected a float32 array, got float64$"):
        dnfkit.SosFilter(dnfkit.butter(2, 0.1), dtype=np.float32).filter(np.zeros(4))
    with pytest.raises(TypeError, match="expected a float64 array, got <U1"):
        dnfkit.welch(["a", "b"])
    with pytest.raises(TypeError, match="dtype: expected float64 or float32, got int32"):
        dnfkit.LmsFilter(dtype=np.int32)
    with pytest.raises(TypeError, match="events: expected integer sample indices, got float64"):
        dnfkit.average_epochs(X, [1.5], 250.0)


def test_lists_are_converted():
    f, g = dnfkit.DeepNeuronalFilter(250.0, taps=4), dnfkit.DeepNeuronalFilter(250.0, taps=4)
    assert np.array_equal(f.filter([1, 2, 3], [0.5, 0.25, 0]), g.filter(np.array([1.0, 2, 3]), np.array([0.5, 0.25, 0])))
    # ... but never rounded: a float32 block takes no list of Python floats.
    with pytest.raises(TypeError, match=r"^x: expected a float32 array, got float64$"):
        dnfkit.LmsFilter(dtype=np.float32).filter([0.1, 0.2])
    with pytest.raises(ValueError, match=r"^x: expected a 1-D array, got 0 dimensions$"):
        dnfkit.sosfilt(dnfkit.butter(2, 0.1), 1.0)


def test_shapes_and_lengths_are_value_errors():
    f = dnfkit.DeepNeuronalFilter(250.0, taps=10)
    with pytest.raises(ValueError, match=r"^DeepNeuronalFilter.filter: signal has 5 samples but reference has 4$"):
        f.filter(np.zeros(5), np.zeros(4))
    with pytest.raises(ValueError, match=r"^signal: expected a 1-D array, got 2 dimensions$"):
        f.filter(np.zeros((2, 5)), np.zeros(5))
    with pytest.raises(ValueError, match=r"^clean: signal, reference and trigger differ in length$"):
        dnfkit.clean(np.zeros(5), np.zeros(5), 250.0, np.zeros(6))
    with pytest.raises(ValueError, match=r"^LmsFilter.adapt: x has 3 samples but desired has 2$"):
        dnfkit.LmsFilter().adapt(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match=r"sos: expected shape \(n_sections, 6\), got \(2, 5\)"):
        dnfkit.sosfilt(np.zeros((2, 5)), X)
    with pytest.raises(ValueError, match=r"LMS: 2 weights for a filter of 32 taps"):
        dnfkit.LmsFilter().weights = np.zeros(2)


def test_non_contiguous_and_byte_swapped_arrays_are_copied():
    big = np.vstack([X, R]).T.copy()  # columns are strided views
    assert not big[:, 0].flags.c_contiguous
    a = dnfkit.DeepNeuronalFilter(250.0, taps=8).filter(big[:, 0], big[:, 1])
    b = dnfkit.DeepNeuronalFilter(250.0, taps=8).filter(X.copy(), R.copy())
    assert np.array_equal(a, b)
    swapped = X.astype(">f8")
    assert np.array_equal(dnfkit.sosfilt(dnfkit.butter(2, 0.1), swapped), dnfkit.sosfilt(dnfkit.butter(2, 0.1), X))
    assert np.array_equal(dnfkit.sosfilt(dnfkit.butter(2, 0.1), X[::2]), dnfkit.sosfilt(dnfkit.butter(2, 0.1), X[::2].copy()))


def test_configuration_errors_carry_the_cpp_messages():
    # The schema's check, as for Chain and the command line; then the C++ one, naming the keyword.
    with pytest.raises(ValueError, match=r"^keyword taps: dnf.taps: expected a whole number >= 1, got 0$"):
        dnfkit.DeepNeuronalFilter(250.0, taps=0)
    with pytest.raises(ValueError, match=r"^keyword learning_rate: DNF: learning rate -1 must be finite and non-negative$"):
        dnfkit.DeepNeuronalFilter(250.0, learning_rate=-1.0)
    with pytest.raises(ValueError, match=r'dnf.activation: expected one of "tanh", .*, got "softmax"$'):
        dnfkit.DeepNeuronalFilter(250.0, activation="softmax")
    with pytest.raises(ValueError, match=r"^butterworth: order 0"):
        dnfkit.butter(0, 10.0, fs=250.0)
    with pytest.raises(ValueError, match=r"^butterworth: .*frequency 200"):
        dnfkit.butter(2, 200.0, fs=250.0)
    with pytest.raises(ValueError, match="^LmsConfig: taps must be at least 1, got 0$"):
        dnfkit.LmsFilter(taps=0)
    with pytest.raises(ValueError, match=r"^welch: noverlap 300"):
        dnfkit.welch(X, nperseg=200, noverlap=300)
    with pytest.raises(ValueError, match="kaiser window needs its beta"):
        dnfkit.welch(X, window="kaiser")
    with pytest.raises(ValueError, match=r"^epochs: tmin"):
        dnfkit.average_epochs(X, [100], 250.0, tmin=0.5, tmax=0.1)


def test_chain_settings_errors_name_the_keyword_and_key():
    with pytest.raises(ValueError, match=r"^keyword taps: dnf.taps: expected a whole number >= 1, got 0$"):
        dnfkit.Chain(250.0, taps=0)
    with pytest.raises(TypeError, match=r"^keyword normalise: dnf.normalise: expected true or false, got 3$"):
        dnfkit.Chain(250.0, normalise=3)
    with pytest.raises(TypeError, match=r"^keyword taps: dnf.taps: expected a whole number >= 1, got 2.5$"):
        dnfkit.Chain(250.0, taps=2.5)
    with pytest.raises(TypeError, match=r'^prefilter\["enabled"\]: prefilter.enabled: expected true or false, got "no"$'):
        dnfkit.Chain(250.0, prefilter={"enabled": "no"})
    with pytest.raises(ValueError, match=r'^keyword activation: dnf.activation: expected one of "tanh"'):
        dnfkit.Chain(250.0, activation="softmax")
    with pytest.raises(TypeError, match=r"^unexpected keyword argument 'rls' \(the chain settings are the TOML keys: taps, "):
        dnfkit.clean(X, R, 250.0, rls=True)
    with pytest.raises(TypeError, match=r"^baselines\[rls\]: unknown key of \[baselines\]$"):
        dnfkit.Chain(250.0, baselines={"rls": True})
    with pytest.raises(ValueError, match=r"^dnf.taps is given twice"):
        dnfkit.Chain(250.0, taps=20, dnf={"taps": 30})
    with pytest.raises(ValueError, match=r"^keyword signal_highpass: high-pass 200 Hz must lie between 0 and fs/2 = 125 Hz$"):
        dnfkit.Chain(250.0, signal_highpass=200.0)
    with pytest.raises(ValueError, match=r"^sampling rate -1 Hz must be positive$"):
        dnfkit.Chain(-1.0)
    with pytest.raises(TypeError, match=r"got an object of type list"):
        dnfkit.Chain(250.0, taps=[50])
    # numpy scalars are numbers
    assert dnfkit.Chain(250.0, taps=np.int64(20), mains=np.float64(60)).settings["dnf.taps"] == 20


def test_chain_files(tmp_path):
    chain = dnfkit.Chain(250.0, taps=20)
    chain.save(tmp_path / "c.toml")
    with pytest.raises(ValueError, match=r"a loaded chain brings its own settings, and these differ from them:\n"
                                         r"  keyword taps: dnf.taps = 30, the loaded chain has 20"):
        dnfkit.Chain.load(tmp_path / "c.toml", taps=30)
    with pytest.raises(FileNotFoundError, match="nothing.toml: no such file"):
        dnfkit.Chain.load(tmp_path / "nothing.toml")
    (tmp_path / "bad.toml").write_text("[dnf]\ntaps = 50\n")
    with pytest.raises(ValueError, match="chain: missing: not a dnfkit chain file"):
        dnfkit.Chain.load(tmp_path / "bad.toml")
    (tmp_path / "cfg.toml").write_text("[dnf]\nnormalise = 3\n")
    with pytest.raises(ValueError, match=r"cfg.toml:2: dnf.normalise: expected true or false, got the integer 3"):
        dnfkit.Chain(250.0, config=str(tmp_path / "cfg.toml"))
    with pytest.raises(ValueError, match=r"the chain ran at 250 Hz, the recording is at 500 Hz"):
        dnfkit.clean(X, R, 500.0, load_chain=tmp_path / "c.toml")
    (tmp_path / "dnf.txt").write_text("garbage")
    with pytest.raises(ValueError, match=r"dnf.txt: "):
        dnfkit.DeepNeuronalFilter.load(tmp_path / "dnf.txt", 250.0)
    with pytest.raises(FileNotFoundError):
        dnfkit.DeepNeuronalFilter.load(tmp_path / "none.txt", 250.0)


def test_nan_follows_the_library_policy():
    # Streaming blocks: NaN out for that sample, counted, then as from rest.
    x = X.copy()
    x[100] = np.nan
    f = dnfkit.DeepNeuronalFilter(250.0, taps=10, delay=0)
    y = f.filter(x, R)
    assert np.isnan(y[100]) and np.isfinite(y[101:]).all() and f.nonfinite_events == 1
    s = dnfkit.SosFilter(dnfkit.butter(2, 0.1))
    z = s.filter(x)
    assert np.isnan(z[100]) and np.isfinite(z[101:]).all() and s.nonfinite_events == 1
    res = dnfkit.clean(x, R, 250.0)
    assert res.nonfinite >= 1
    # Batch analyses refuse it, naming the sample.
    with pytest.raises(ValueError, match="100"):
        dnfkit.welch(x, nperseg=64)
    with pytest.raises(ValueError):
        dnfkit.sosfiltfilt(dnfkit.butter(2, 0.1), x)
