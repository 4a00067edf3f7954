"""dnfkit: the Deep Neuronal Filter and its cleaning chain for EEG, with numpy arrays.

The C++ library of the dnfkit project (``_dnfkit``, built with pybind11) with:

- :class:`DeepNeuronalFilter`: the chain's DNF alone, streaming (``filter(signal, reference)``), with the
  chain's settings (``DeepNeuronalFilter(fs, taps=50, power_seconds=10.0)``);
- :class:`Chain` and :func:`clean`: the whole cleaning chain of ``dnfkit clean`` and ``dnfkitd``
  (pre-filters, DNF, LMS/NLMS/Laplace baselines), with the TOML keys as keyword arguments;
- dsp blocks: :func:`butter` (scipy ``sos`` arrays), :func:`sosfilt` and :class:`SosFilter`,
  :class:`LmsFilter`, :func:`welch`, :func:`average_epochs`, :func:`paper_evoked`, :func:`paper_snr`,
  :func:`find_r_peaks`, :func:`beat_locked_snr`;
- recordings: :func:`read_recording`, :func:`write_recording`, :func:`chain_columns`, :func:`simulate`;
- :mod:`dnfkit.mne`: :func:`dnfkit.mne.clean_raw` on an ``mne.io.Raw``.

Streaming objects keep their state: a recording processed in chunks of any size gives bit for bit
the result of one call. Arrays are float64 (float32 where a block offers ``dtype=numpy.float32``);
another dtype is a TypeError, not a silent cast; non-contiguous arrays are copied. The GIL is
released while C++ runs.
"""

from __future__ import annotations

import os as _os
from typing import Any, Dict, Mapping, Optional

import numpy as _np

from . import _dnfkit
from ._dnfkit import (  # noqa: F401  (re-exported)
    DeepNeuronalFilter,
    LmsFilter,
    SosFilter,
    average_epochs,
    beat_locked_snr,
    best_fit_gain,
    butter,
    chain_columns,
    chain_schema,
    evoked_signal_power,
    find_r_peaks,
    noise_band_power,
    paper_evoked,
    paper_snr,
    read_recording,
    scale_invariant_snr_db,
    simulate,
    snr_db,
    sosfilt,
    sosfilt_zi,
    sosfiltfilt,
    welch,
    write_recording,
)

__version__ = _dnfkit.__version__

__all__ = [
    "Chain", "CleanResult", "DeepNeuronalFilter", "LmsFilter", "SosFilter", "average_epochs",
    "beat_locked_snr", "best_fit_gain", "butter", "chain_schema", "clean", "evoked_signal_power",
    "baselines", "chain_columns", "find_r_peaks", "noise_band_power", "output_columns", "paper_evoked", "paper_snr", "read_recording",
    "resolve_settings", "scale_invariant_snr_db", "simulate", "snr_db", "sosfilt", "sosfilt_zi",
    "sosfiltfilt", "welch", "write_recording",
]

#: The registered baseline cancellers, in column order (``dnf::baseline_types()``).
baselines = tuple(b["name"] for b in _dnfkit.baselines())
#: The columns of a cleaned recording, in order (the baselines' only when computed).
output_columns = ("time", "signal", "dnf", "remover", *(c for b in _dnfkit.baselines() for c in b["columns"]),
                  "trigger", "reference")


def _settings_help() -> str:
    lines = []
    for section in ("dnf", "prefilter", "baselines"):
        lines.append(f"  [{section}]")
        for s in chain_schema():
            if s["section"] == section:
                lines.append(f"    {s['key']} ({s['type']}): {s['help']}")
    return "\n".join(lines)


_SETTINGS_DOC = """
    Settings are the TOML keys of ``dnfkit clean --config`` (one schema,
    pipeline/chain_settings.hpp), given as keyword arguments by their key
    (``taps=50``, ``mains=60.0``, ``lms=False``: every key is unique across
    the sections), by their dotted name (``**{"dnf.taps": 50}``) or as
    section dictionaries (``dnf={"taps": 50}, prefilter={"mains": 60.0}``).
    Types are strict as in TOML (a count takes an int, a number an int or a
    float, a switch a bool); a wrong type is a TypeError, a bad value a
    ValueError, both with the C++ message. What is not given comes from the
    defaults for fs (taps = fs/5, delay = taps/2, warm-up = the pre-filters'
    settling time + taps, ...), as in ``dnfkit clean``.

    The keys:
"""


class CleanResult(dict):
    """The columns of a cleaned recording, as ``dnfkit clean`` writes them: a dict {name: float64 array}.

    Keys in order: ``time`` (seconds of each output sample, counted over every call of a chain),
    ``signal`` (the pre-filtered signal delayed by ``delay``), ``dnf``, ``remover``, the baselines
    computed (``lms``, ``nlms``, ``laplace``), ``trigger`` (delayed by ``delay``) and ``reference``
    (the pre-filtered reference, delayed). Every column is aligned with the DNF output.

    Attributes: ``fs``; ``delay`` (samples); ``divergences`` and ``nonfinite`` (counts so far);
    ``events`` (rows of this call where the delayed trigger rises through 0.5);
    ``distance_times`` and ``distances`` (per-layer weight distances, 10 per second:
    ``dnfkit clean --weight-distances``); ``guard`` (the do-no-harm guard over the run, None without
    pre-filter: ``applied`` share of the remover, ``signal_band_snr_db`` below ``below_hz`` (capped at
    +-99; ``signal_band_snr`` says it: "+13.1 dB", "no noise found yet", "noise everywhere: estimate capped"),
    ``loss_db`` and ``added`` beyond the noise, ``held_back_share``, ``warning``, and ``summary``,
    the sentence ``dnfkit clean`` prints); ``samples`` (run so far).
    """

    fs: float
    delay: int
    divergences: int
    nonfinite: int
    events: _np.ndarray
    distance_times: _np.ndarray
    distances: _np.ndarray
    guard: Optional[dict]
    samples: int

    def __init__(self, columns: Mapping[str, _np.ndarray], info: Mapping[str, Any]):
        super().__init__(columns)
        for k, v in info.items():
            setattr(self, k, v)

    def to_structured(self) -> _np.ndarray:
        """The columns as one numpy structured array (one float64 field per column)."""
        n = len(next(iter(self.values()))) if self else 0
        out = _np.empty(n, dtype=[(k, _np.float64) for k in self])
        for k, v in self.items():
            out[k] = v
        return out

    @property
    def signal_loss(self) -> Optional[bool]:
        """True when the output probably lost signal (the guard's warning), None without the guard."""
        if self.guard is None:
            return None
        return bool(self.guard["warning"])


class Chain:
    """The whole cleaning chain of ``dnfkit clean`` and ``dnfkitd``, streaming.

    ``Chain(fs, config=None, references=1, **settings)``: pre-filters (0.5 Hz signal and 40 Hz
    reference high-pass, mains band-stop), the DNF, and the baselines (:data:`baselines`) on the
    same delay. ``references=K`` takes K references (``reference`` in :meth:`run` is then a list
    of K arrays, or a K x n array): the DNF sees K delay lines, and so does every baseline.
    ``config`` is a TOML file whose [dnf], [prefilter] and [baselines] sections apply where no
    keyword gives the key (keywords win, as flags do on the command line).

    ``run(signal, reference, trigger=None)`` cleans equal-length float64 arrays and returns a
    :class:`CleanResult`; the chain keeps its state, so running a recording in chunks gives the
    numbers of one call, the time column included. ``save(path)`` writes the trained chain
    (``--save-chain``); ``Chain.load(path, **settings)`` continues from one (``--load-chain``:
    settings given must agree with the file's).
    """

    __doc__ = (__doc__ or "") + _SETTINGS_DOC + _settings_help()

    def __init__(self, fs: float, config: Optional[str] = None, references: int = 1, **settings: Any):
        self._chain = _dnfkit.Chain(fs, config=config, references=references, **settings)

    @classmethod
    def load(cls, path: "str | _os.PathLike[str]", **settings: Any) -> "Chain":
        """The chain saved in ``path`` (by :meth:`save` or ``dnfkit clean --save-chain``), settings and weights.

        Settings given must agree with the file's (ValueError naming both values otherwise). The
        pre-filters and delay lines start from rest; learning waits for the warm-up.
        """
        self = cls.__new__(cls)
        self._chain = _dnfkit.Chain.load(path, **settings)
        return self

    def run(self, signal: Any, reference: Any, trigger: Any = None) -> CleanResult:
        """Cleans equal-length float64 arrays (trigger: optional, zeros when None); see :class:`CleanResult`."""
        columns, info = self._chain.run(signal, reference, trigger)
        return CleanResult(columns, info)

    def save(self, path: "str | _os.PathLike[str]") -> None:
        """Writes the whole trained chain as TOML (settings, DNF, LMS/NLMS weights), atomically."""
        self._chain.save(path)

    @property
    def fs(self) -> float:
        """Sampling rate in Hz."""
        return self._chain.fs

    @property
    def delay(self) -> int:
        """The DNF's signal delay D in samples: every output column lags the input by D."""
        return self._chain.delay

    @property
    def samples(self) -> int:
        """Samples run so far."""
        return self._chain.samples

    @property
    def references(self) -> int:
        """How many references the chain takes."""
        return self._chain.references

    @property
    def settings(self) -> Dict[str, Any]:
        """Every setting that runs, {'section.key': value}: ``Chain(fs, **chain.settings)`` builds the same chain."""
        return self._chain.settings

    def __repr__(self) -> str:
        s = self.settings
        return (f"dnfkit.Chain(fs={self.fs:g}, taps={s['dnf.taps']}, layers={s['dnf.layers']}, "
                f"delay={self.delay}, samples={self.samples})")


def resolve_settings(fs: float, **settings: Any) -> Dict[str, Any]:
    """The whole chain configuration that these settings give at ``fs``, as {'section.key': value}."""
    return _dnfkit.resolve_settings(fs, **settings)


def clean(signal: Any, reference: Any, fs: float, trigger: Any = None, *, config: Optional[str] = None,
          load_chain: "Optional[str | _os.PathLike[str]]" = None, **settings: Any) -> CleanResult:
    """Cleans a whole recording as ``dnfkit clean`` does and returns its columns.

    signal, reference (and trigger): equal-length float64 arrays; fs: Hz; several references as a
    list of arrays or a K x n array (``--reference-column 3,5,6``). Returns a
    :class:`CleanResult`, a dict {column: array} with the columns of ``dnfkit clean``'s TSV
    (:data:`output_columns`; baselines as computed), the same numbers
    bit for bit. ``load_chain`` starts from a saved chain (its settings apply, and settings given
    must agree); ``config`` reads a TOML file's chain sections (keywords win).
    """
    chain = _chain_for("clean", fs, config, load_chain, settings, _reference_count(reference))
    return chain.run(signal, reference, trigger)


def _reference_count(reference: Any) -> int:
    """K for a run's ``reference``: a list or tuple of arrays, or the rows of a 2-D array; else 1."""
    if isinstance(reference, _np.ndarray):
        return reference.shape[0] if reference.ndim == 2 else 1
    if isinstance(reference, (list, tuple)) and reference and isinstance(reference[0], (_np.ndarray, list, tuple)):
        return len(reference)
    return 1


def _chain_for(caller: str, fs: float, config: Optional[str], load_chain: "Optional[str | _os.PathLike[str]]",
               settings: Dict[str, Any], references: int = 1) -> Chain:
    """The chain of :func:`clean` and :func:`dnfkit.mne.clean_raw`: ``Chain.load(load_chain)`` (``--load-chain``,
    at the recording's fs) or ``Chain(fs, config=config, references=references)``, with ``settings``."""
    if load_chain is None:
        return Chain(fs, config=config, references=references, **settings)
    if config is not None:
        raise ValueError(f"{caller}: give config or load_chain, not both (a loaded chain brings its settings)")
    chain = Chain.load(load_chain, **settings)
    if chain.fs != fs:
        raise ValueError(f"{_os.fspath(load_chain)}: the chain ran at {chain.fs:.10g} Hz, the recording is at {fs:.10g} Hz")
    return chain


clean.__doc__ = (clean.__doc__ or "") + _SETTINGS_DOC + _settings_help()
