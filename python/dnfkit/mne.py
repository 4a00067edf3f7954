"""dnfkit for MNE-Python: clean a channel of an ``mne.io.Raw`` with the DNF chain.

>>> import mne, dnfkit.mne
>>> raw = mne.io.read_raw_edf("recording.edf", preload=True)
>>> cleaned = dnfkit.mne.clean_raw(raw, signal="Cz", reference="Ring", mains=50.0)
>>> cleaned.compute_psd(picks=["Cz", "Cz_dnf"]).plot()
>>> cap = dnfkit.mne.clean_raw(raw, signal=["Cz", "Pz"], reference={"Cz": "RingCz", "Pz": "RingPz"})

Only this module imports MNE; ``import dnfkit`` does not need it.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import CleanResult, _chain_for, baselines as _BASELINES

__all__ = ["clean_raw", "WARMUP_DESCRIPTION", "END_DESCRIPTION"]

#: Annotation over the start, where the DNF has not learnt yet (its warm-up). ``BAD_`` so that MNE's
#: ``reject_by_annotation`` (PSDs, epochs) leaves it out.
WARMUP_DESCRIPTION = "BAD_dnf_warmup"
#: Annotation over the last ``delay`` samples, for which the chain has no output yet (set to 0).
END_DESCRIPTION = "BAD_dnf_end"

def _baselines_wanted(baselines: Union[bool, str, Iterable[str]]) -> Sequence[str]:
    if baselines is True:
        return _BASELINES
    if baselines is False or baselines is None:
        return ()
    names = (baselines,) if isinstance(baselines, str) else tuple(baselines)
    for b in names:
        if b not in _BASELINES:
            raise ValueError(f"clean_raw: baselines: '{b}': expected any of {', '.join(_BASELINES)} (or True/False)")
    return names


def clean_raw(raw: Any, signal: Union[str, Sequence[str]] = "Cz",
              reference: Union[str, Sequence[str], Mapping[str, Union[str, Sequence[str]]]] = "Ring", *,
              name: Optional[str] = None, remover: bool = False, baselines: Union[bool, str, Iterable[str]] = False,
              annotate: bool = True, config: Optional[str] = None, load_chain: Optional[str] = None,
              threads: Optional[int] = None, **settings: Any) -> Any:
    """A copy of ``raw`` with the DNF-cleaned ``signal`` channel(s) added, on the original time axis.

    raw: an ``mne.io.Raw`` (loaded or not; it is not changed). signal: a channel name (the inner
    electrode) or a list of them (a cap: each cleaned by a chain of its own, in one call).
    reference: the ring electrode's name, a list of names (a chain of K references, the same for
    every signal), or a mapping from each signal to its reference(s), e.g.
    ``{"Cz": "RingCz", "Pz": ["RingPz", "EMG"]}``. Each chain is :class:`dnfkit.Chain` at
    ``raw.info['sfreq']`` with ``settings`` (the TOML keys, e.g. ``taps=50, mains=60.0``),
    ``config`` (a TOML file) or ``load_chain`` (a saved chain, one signal only), exactly as
    ``dnfkit clean`` runs it. Several signals run on ``threads`` threads at once (default: one
    per core, as ``dnfkit clean``); each gives exactly what it gives alone.

    Each new channel ``name`` (default ``"<signal>_dnf"``; ``name`` only with one signal) copies its
    signal channel's info: type, unit, calibration, location. ``remover=True`` adds
    ``"<signal>_remover"``; ``baselines=True`` (or a list of :data:`dnfkit.baselines`) adds
    ``"<signal>_lms"`` etc. The chain's outputs lag their input by the DNF's delay D; here they are
    moved back by D samples so that they line up with ``signal`` (an evoked potential stays at its
    latency, events stay valid). The last D samples have no output yet and are 0.

    annotate=True adds the annotations ``BAD_dnf_warmup`` over the warm-up (the first
    ``dnf.warmup`` samples: pre-filter settling and the delay line filling, before any learning;
    the longest of the chains') and ``BAD_dnf_end`` over the last D samples (the longest D); MNE's
    ``reject_by_annotation`` then leaves both out. The original annotations, ``raw.info`` and
    every channel stay as they were. The result's ``raw.dnfkit`` (an attribute) is the
    :class:`dnfkit.CleanResult` of the run, or with a list of signals a dict of them by signal.
    """
    import mne  # only this function needs MNE

    if not isinstance(raw, mne.io.BaseRaw):
        raise TypeError(f"clean_raw: raw: expected an mne.io.Raw, got {type(raw).__name__}")
    many = not isinstance(signal, str)
    signals = list(signal) if many else [signal]
    if not signals:
        raise ValueError("clean_raw: signal: no channel given")
    if len(set(signals)) != len(signals):
        raise ValueError(f"clean_raw: signal: a channel is named twice ({', '.join(signals)})")
    if many and name is not None:
        raise ValueError("clean_raw: name: only with one signal (several get '<signal>_dnf')")
    if many and load_chain is not None and len(signals) > 1:
        raise ValueError("clean_raw: load_chain: a saved chain is one signal's (clean each signal in its own call)")
    if isinstance(reference, Mapping):
        missing = [s for s in signals if s not in reference]
        if missing:
            raise ValueError(f"clean_raw: reference: no reference given for {', '.join(missing)}")
        references = {s: [reference[s]] if isinstance(reference[s], str) else list(reference[s]) for s in signals}
    else:
        shared = [reference] if isinstance(reference, str) else list(reference)
        references = {s: shared for s in signals}
    for s in signals:
        if not references[s]:
            raise ValueError(f"clean_raw: reference: no channel given for {s}")
        for role, ch in (("signal", s), *(("reference", r) for r in references[s])):
            if ch not in raw.ch_names:
                raise ValueError(f"clean_raw: {role} channel '{ch}' is not in the recording (channels: "
                                 f"{', '.join(raw.ch_names)})")
    wanted = _baselines_wanted(baselines)
    if load_chain is None:  # compute only the baselines asked for, unless the settings name them
        for b in _BASELINES:  # (as keys or dotted: baselines={...} is this function's own argument)
            if b not in settings and f"baselines.{b}" not in settings:
                settings[b] = b in wanted
    fs = float(raw.info["sfreq"])
    needed = list(dict.fromkeys(signals + [r for s in signals for r in references[s]]))
    data = {ch: np.ascontiguousarray(row) for ch, row in zip(needed, raw.get_data(picks=needed))}
    chains = {s: _chain_for("clean_raw", fs, config, load_chain, dict(settings), len(references[s])) for s in signals}
    n = raw.n_times

    def run(s: str) -> CleanResult:
        refs = [data[r] for r in references[s]]
        return chains[s].run(data[s], refs[0] if len(refs) == 1 else refs)

    # Chain.run releases the GIL: the chains run at once on the threads.
    workers = max(1, min(len(signals), threads if threads is not None else (os.cpu_count() or 1)))
    if workers == 1:
        results = {s: run(s) for s in signals}
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            results = dict(zip(signals, pool.map(run, signals)))

    columns = []  # (signal, new channel, column, delay)
    for s in signals:
        result = results[s]
        columns.append((s, name or f"{s}_dnf", result["dnf"], result.delay))
        if remover:
            columns.append((s, f"{s}_remover", result["remover"], result.delay))
        for b in wanted:
            if b not in result:
                raise ValueError(f"clean_raw: the chain computes no {b} baseline (settings turn it off)")
            columns.append((s, f"{s}_{b}", result[b], result.delay))
    for _, ch, _, _ in columns:
        if ch in raw.ch_names:
            raise ValueError(f"clean_raw: the recording already has a channel '{ch}' (choose name=...)")

    def aligned(column: np.ndarray, d: int) -> np.ndarray:
        out = np.zeros(n)
        if d < n:
            out[: n - d] = column[d:]
        return out

    out = raw.copy().load_data()
    added = []
    for s, ch, column, d in columns:
        info = mne.pick_info(raw.info, [raw.ch_names.index(s)], copy=True)
        mne.rename_channels(info, {s: ch})  # a bad signal channel makes a bad cleaned one
        added.append(mne.io.RawArray(aligned(column, d)[np.newaxis, :], info, first_samp=raw.first_samp, verbose=False))
    out.add_channels(added, force_update_info=True)

    if annotate:
        warmup = min(max(int(c.settings["dnf.warmup"]) for c in chains.values()), n)
        d = max(r.delay for r in results.values())
        onsets, durations, descriptions = [], [], []
        if warmup > 0:
            onsets.append(0.0), durations.append(warmup / fs), descriptions.append(WARMUP_DESCRIPTION)
        if d > 0:
            start = max(n - d, 0)
            onsets.append(start / fs), durations.append((n - start) / fs), descriptions.append(END_DESCRIPTION)
        if onsets:
            # Onsets relative to the first sample: shifted by first_time when annotations
            # are kept relative to the measurement date.
            shift = out.first_time if out.annotations.orig_time is not None else 0.0
            out.set_annotations(out.annotations + mne.Annotations(np.asarray(onsets) + shift, durations,
                                                                  descriptions, orig_time=out.annotations.orig_time))
    out.dnfkit = results if many else results[signals[0]]
    return out
