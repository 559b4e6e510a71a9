"""Turn a bag of the HPA suite into time-aligned numpy columns named like ``SimResult.data``.

One row per control sample: the sample stamps are the header stamps of ``joint_states``
(each stamp once: lock-step resends carry the same stamp and values, the first message is
kept). Every other topic is aligned by the **header stamp** of its messages, which the suite
sets to the stamp of the sample a message belongs to or answers (docs/interfaces.md); a
topic without a message for a sample gives NaN there.

=================================  =========================================================
topic                              columns
=================================  =========================================================
``joint_states``                   ``theta, x, theta_dot, x_dot`` and ``meas_theta, meas_x,
                                   meas_theta_dot, meas_x_dot``; ``meas_F_a_0/1`` (effort)
``pressures``                      ``P_theta, P_rod, P_m1, P_m2`` and ``meas_P_*``
``handle_wrench``                  ``F_handle_X`` (force.x), ``F_handle_Y`` (force.z),
                                   ``meas_F_X/Y`` and ``F_human_0/1`` = J_tipᵀ F_handle at the
                                   measured q (``hpa_core.arm``, exactly as the controller)
``controller_state``               ``ctrl_<name>`` for every name (``ControllerOutput.flat()``)
``guidance_force``                 ``F_guide_0/1``
``guidance_state``                 ``guide_<name>`` (``GuidanceOutput.flat()``)
``flow_command``                   ``Q_theta_cmd, Q_x_cmd``
``sim/ground_truth`` (optional)    ``gt_<name>`` for every label; names that are columns of
                                   ``SimResult.data`` (``theta``, ``F_human_0``, ``F_env_0``
                                   ...) *replace* the measured value in that column
=================================  =========================================================

The bag holds what the nodes exchanged, i.e. measured values, not the plant's true state:
``theta`` etc. are the (noisy, quantized) measurements and the environment force is not
observable, so ``F_env_0/1`` are **0** (``env_force_source = "assumed_zero"``) unless the
optional ground-truth topic provides them (``"ground_truth"``).

Times: ``t`` [s] is the stamp relative to the first sample (``t0_ns``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hpa_bag.reader import BagReader
from hpa_core.arm import Arm, mtv2
from hpa_core.wire import FLOW_NAMES, GROUND_TRUTH, JOINT_NAMES, PRESSURE_NAMES, topic_names

__all__ = ["BagColumns", "bag_columns", "topic_names", "GROUND_TRUTH", "Progress"]



class Progress:
    """Progress of reading a long bag: a bar on stderr (:func:`hpa_tools.progress.progress_bar`).

    Parameters
    ----------
    total : int
        Messages to read.
    label : str
        Label of the bar.
    enabled : bool or None
        Force on/off; None: on when ``total`` ≥ ``threshold`` and the stream is a terminal.
    threshold : int
        Message count from which a bag counts as long.
    stream : file, optional
        Where to draw (stderr).

    """

    def __init__(self, total: int, label: str = "reading bag", enabled: bool | None = None,
                 threshold: int = 50_000, stream: Any = None) -> None:
        from hpa_tools.progress import progress_bar

        self.total = max(int(total), 1)
        on = enabled if enabled is not None else (None if total >= threshold else False)
        self._bar = progress_bar(self.total, label, unit="msg", enabled=on,
                                 stream=stream)

    def update(self, done: int) -> None:
        """Report ``done`` messages read so far."""
        if done > self._bar.n:
            self._bar.update(done - self._bar.n)

    def finish(self) -> None:
        """Complete and close the bar."""
        self.update(self.total)
        self._bar.close()


@dataclass
class BagColumns:
    """Time-aligned columns of a bag.

    Attributes
    ----------
    t : ndarray (N,)
        Sample time relative to the first sample [s].
    stamps_ns : ndarray of int64 (N,)
        Header stamps of the samples [ns].
    columns : dict of str to ndarray (N,)
        See the module docstring.
    t0_ns : int
        Stamp of the first sample.
    counts : dict
        Messages read per topic.
    missing : dict
        Per topic, samples without a message of that stamp (topics present in the bag).
    duplicates : dict
        Per topic, extra messages with a stamp already seen (lock-step resends).
    env_force_source : str
        ``ground_truth`` or ``assumed_zero``.
    ground_truth : list of str
        Labels of the ground-truth topic (empty without it).
    notes : list of str
        Human-readable remarks for the report.

    """

    t: np.ndarray
    stamps_ns: np.ndarray
    columns: dict[str, np.ndarray]
    t0_ns: int
    counts: dict[str, int] = field(default_factory=dict)
    missing: dict[str, int] = field(default_factory=dict)
    duplicates: dict[str, int] = field(default_factory=dict)
    env_force_source: str = "assumed_zero"
    ground_truth: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.columns[key]

    def __contains__(self, key: str) -> bool:
        return key in self.columns

    def valid_rows(self, names: Iterable[str]) -> np.ndarray:
        """Boolean mask of the rows where every column in ``names`` (that exists) is finite."""
        mask = np.ones(len(self.t), dtype=bool)
        for n in names:
            if n in self.columns:
                mask &= np.isfinite(self.columns[n])
        return mask

    def select(self, mask: np.ndarray) -> BagColumns:
        """A copy with only the rows of ``mask``."""
        return BagColumns(self.t[mask], self.stamps_ns[mask],
                          {k: v[mask] for k, v in self.columns.items()}, self.t0_ns,
                          dict(self.counts), dict(self.missing), dict(self.duplicates),
                          self.env_force_source, list(self.ground_truth), list(self.notes))


def _stamp(msg: Any) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def _by_name(msg: Any, names: Iterable[str], fld: str = "position") -> list[float]:
    vals = list(getattr(msg, fld))
    index = {n: i for i, n in enumerate(msg.name)}
    return [float(vals[index[n]]) if n in index and index[n] < len(vals) else math.nan
            for n in names]


def _labelled(msg: Any) -> dict[str, float]:
    vals = list(msg.position)
    return {n: float(vals[i]) for i, n in enumerate(msg.name) if i < len(vals)}


#: SimResult column names a ground-truth label may replace
TRUE_COLUMNS = ("theta", "x", "theta_dot", "x_dot", "P_theta", "P_m1", "P_m2", "F_handle_X",
                "F_handle_Y", "F_human_0", "F_human_1", "F_env_0", "F_env_1")


def bag_columns(bag: Any, *, namespace: str = "/hpa", progress: bool | None = None,
                progress_label: str = "reading bag",
                on_message: Callable[[Any], None] | None = None) -> BagColumns:
    """Read a bag into :class:`BagColumns` (see the module docstring).

    Parameters
    ----------
    bag : path-like or BagReader
        The bag.
    namespace : str
        Namespace of the suite's topics.
    progress : bool or None
        Percentage on stderr: True / False, None = only for long bags (≥ 50 000 messages).
    progress_label : str
        Prefix of the progress lines.
    on_message : callable, optional
        Called with every deserialized :class:`~hpa_bag.reader.BagMessage` read (to share
        one pass over the bag).

    Returns
    -------
    BagColumns

    Raises
    ------
    ValueError
        When the bag has no ``joint_states`` message.

    """
    reader = bag if isinstance(bag, BagReader) else BagReader(bag)
    tn = topic_names(namespace)
    wanted = set(tn.values())
    infos = reader.topics
    total = sum(infos[t].message_count for t in wanted if t in infos)
    prog = Progress(total, progress_label, progress)
    per_topic: dict[str, dict[int, Any]] = {t: {} for t in wanted}
    counts: dict[str, int] = dict.fromkeys(wanted, 0)
    duplicates: dict[str, int] = dict.fromkeys(wanted, 0)
    done = 0
    for m in reader.messages(topics=wanted):
        done += 1
        prog.update(done)
        if on_message is not None:
            on_message(m)
        counts[m.topic] += 1
        try:
            ns = _stamp(m.msg)
        except AttributeError:
            continue
        store = per_topic[m.topic]
        if ns in store:
            duplicates[m.topic] += 1
        else:
            store[ns] = m.msg
    prog.finish()
    js = per_topic[tn["joint_states"]]
    if not js:
        raise ValueError(f"no {tn['joint_states']} messages in {reader.path}")
    stamps = np.array(sorted(js), dtype=np.int64)
    n = len(stamps)
    index = {int(s): i for i, s in enumerate(stamps)}
    cols: dict[str, np.ndarray] = {}
    missing: dict[str, int] = {}

    def col(name: str) -> np.ndarray:
        arr = cols.get(name)
        if arr is None:
            arr = cols[name] = np.full(n, np.nan)
        return arr

    def rows(topic_key: str):
        topic = tn[topic_key]
        store = per_topic[topic]
        if topic in infos:
            missing[topic] = sum(1 for s in stamps if int(s) not in store)
        for ns, msg in store.items():
            i = index.get(ns)
            if i is not None:
                yield i, msg

    for name in ("theta", "x", "theta_dot", "x_dot", "meas_theta", "meas_x", "meas_theta_dot",
                 "meas_x_dot", "meas_F_a_0", "meas_F_a_1"):
        col(name)
    for i, msg in rows("joint_states"):
        q = _by_name(msg, JOINT_NAMES, "position")
        qd = _by_name(msg, JOINT_NAMES, "velocity")
        for a, b, v in (("theta", "meas_theta", q[0]), ("x", "meas_x", q[1]),
                        ("theta_dot", "meas_theta_dot", qd[0]), ("x_dot", "meas_x_dot", qd[1])):
            cols[a][i] = cols[b][i] = v
        if len(msg.effort) == 2:
            fa = _by_name(msg, JOINT_NAMES, "effort")
            cols["meas_F_a_0"][i], cols["meas_F_a_1"][i] = fa
    pnames = (("P_theta", "meas_P_theta"), ("P_rod", "meas_P_rod"), ("P_m1", "meas_P_m1"),
              ("P_m2", "meas_P_m2"))
    for a, b in pnames:
        col(a)
        col(b)
    for i, msg in rows("pressures"):
        for (a, b), v in zip(pnames, _by_name(msg, PRESSURE_NAMES), strict=True):
            cols[a][i] = cols[b][i] = v
    for name in ("F_handle_X", "F_handle_Y", "meas_F_X", "meas_F_Y", "F_human_0", "F_human_1"):
        col(name)
    for i, msg in rows("handle_wrench"):
        fx, fy = float(msg.wrench.force.x), float(msg.wrench.force.z)
        cols["F_handle_X"][i] = cols["meas_F_X"][i] = fx
        cols["F_handle_Y"][i] = cols["meas_F_Y"][i] = fy
        th, x = cols["meas_theta"][i], cols["meas_x"][i]
        if math.isfinite(th) and math.isfinite(x):
            fh = mtv2(Arm.J_tip_f(float(th), float(x)), (fx, fy))
            cols["F_human_0"][i], cols["F_human_1"][i] = fh
    for i, msg in rows("controller_state"):
        for k, v in _labelled(msg).items():
            col("ctrl_" + k)[i] = v
    if tn["guidance_force"] in infos:
        col("F_guide_0")
        col("F_guide_1")
    for i, msg in rows("guidance_force"):
        cols["F_guide_0"][i], cols["F_guide_1"][i] = _by_name(msg, JOINT_NAMES, "effort")
    for i, msg in rows("guidance_state"):
        for k, v in _labelled(msg).items():
            col("guide_" + k)[i] = v
    if tn["flow_command"] in infos:
        col("Q_theta_cmd")
        col("Q_x_cmd")
    for i, msg in rows("flow_command"):
        cols["Q_theta_cmd"][i], cols["Q_x_cmd"][i] = _by_name(msg, FLOW_NAMES)
    gt_names: list[str] = []
    for i, msg in rows("ground_truth"):
        for k, v in _labelled(msg).items():
            col("gt_" + k)[i] = v
            if k not in gt_names:
                gt_names.append(k)
    notes: list[str] = []
    for name in TRUE_COLUMNS:
        if name in gt_names:
            cols[name] = cols["gt_" + name].copy()
    if "F_env_0" in gt_names and "F_env_1" in gt_names:
        env = "ground_truth"
        notes.append(f"ground truth from {tn['ground_truth']}: "
                     + ", ".join(n for n in TRUE_COLUMNS if n in gt_names))
    else:
        env = "assumed_zero"
        cols["F_env_0"] = np.zeros(n)
        cols["F_env_1"] = np.zeros(n)
        notes.append("F_env is not observable from the recorded topics: taken as 0 "
                     f"(no {tn['ground_truth']} with F_env_0/F_env_1 in the bag); the "
                     "passivity supply then counts the human power only")
    if not any(n in gt_names for n in ("theta", "x", "theta_dot", "x_dot")):
        notes.append("theta, x, theta_dot, x_dot, pressures and forces are the recorded "
                     "(measured) values, not the plant's true state")
    t0 = int(stamps[0])
    t = (stamps - t0).astype(np.float64) / 1e9
    return BagColumns(t, stamps, cols, t0, {k: v for k, v in counts.items() if v},
                      missing, {k: v for k, v in duplicates.items() if v}, env, gt_names, notes)


