"""formpursuit: design, certify and simulate a robust cooperative formation-pursuit protocol
for drone swarms without GPS (Gao, Zhang, Li, Cai, Drones 2024, 8, 455), from Python.

The functions mirror the command-line tool's commands, with its options as keyword arguments
and its defaults, and give the same numbers bit for bit (docs/python.md)::

    import formpursuit as fp
    s = fp.Scenario.paper()                 # or Scenario.load(path), Scenario.from_json(text)
    print(fp.analyze(s).to_dict()["network"])
    run = fp.simulate(s, t_end=20)          # run.t (n,), run.p (n, N, 3), ...
    df = run.to_pandas()                    # the CSV's columns

Long calls release the GIL; Ctrl-C (SIGINT) during one raises KeyboardInterrupt within a
second. Errors are :mod:`formpursuit.errors` exceptions.
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union


def _borrow_build_site() -> None:
    """Makes Debian's NumPy (and pandas, matplotlib) importable from another interpreter of the
    version the module was built for, e.g. a pyenv ``python3`` first on PATH, which has none of
    them and cannot install them offline: their folders (``_interpreter.SITE_PACKAGES``) are
    appended to sys.path, after everything of the running interpreter's own."""
    import sys

    from . import _interpreter

    if tuple(sys.version_info[:2]) != tuple(_interpreter.VERSION):
        return
    for folder in _interpreter.SITE_PACKAGES:
        if folder not in sys.path and _os.path.isdir(folder):
            sys.path.append(folder)


try:
    import numpy as np
except ModuleNotFoundError:
    _borrow_build_site()
    import numpy as np

from . import _core
from .errors import DesignError, FormpursuitError, NumericalError, ScenarioError, UsageError

__all__ = [
    "Scenario", "Analysis", "Run", "Robust", "Sweep", "MonteCarlo",
    "analyze", "simulate", "robust", "sweep", "montecarlo", "generate",
    "FormpursuitError", "UsageError", "ScenarioError", "DesignError", "NumericalError",
]
__version__ = "0.1.0"

PathLike = Union[str, "_os.PathLike[str]"]


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pandas is optional: only to_pandas() needs it
        raise ImportError("to_pandas() needs pandas (Debian: apt-get install python3-pandas)") from e
    return pandas


def _path(p: Optional[PathLike]) -> str:
    return "" if p is None else _os.fspath(p)


# ---------------------------------------------------------------------------------------
# Scenario


class Scenario:
    """A validated scenario: the swarm, target, graph, gains and design choices of one run
    (docs/scenario-format.md).

    Build one with :meth:`load`, :meth:`from_json`, :meth:`paper` or :func:`generate`; every
    edit (:meth:`set_w`, :meth:`set_gains`, :meth:`edit`) is validated again by the library and
    raises :class:`ScenarioError` (with ``.path``) without changing the scenario if invalid.
    """

    def __init__(self, handle: "_core.ScenarioHandle") -> None:
        self._h = handle

    # -- construction -------------------------------------------------------------------
    @classmethod
    def load(cls, path: PathLike) -> "Scenario":
        """Reads a scenario file (JSON, ``//`` and ``/* */`` comments allowed), as the CLI's
        ``SCENARIO`` argument does. A file without ``"name"`` is named after its stem.

        Raises:
            ScenarioError: the file is unreadable, empty or invalid (``.path`` names the value).
        """
        return cls(_core.load(_os.fspath(path)))

    @classmethod
    def from_json(cls, text: str, source: str = "scenario") -> "Scenario":
        """Parses scenario JSON text (comments allowed). ``source`` prefixes error messages
        and names a scenario without ``"name"`` (its stem).

        Raises:
            ScenarioError: the text is invalid (``.path`` names the value).
        """
        return cls(_core.parse(text, source))

    @classmethod
    def paper(cls) -> "Scenario":
        """The paper's Section-4 scenario (data/scenarios/paper-sec4.json, embedded): four
        drones, drone 1 the only seer; what the CLI uses without a SCENARIO."""
        return cls(_core.paper())

    # -- reading ------------------------------------------------------------------------
    def to_json(self, indent: int = 2) -> str:
        """The scenario as JSON text without comments (``indent`` spaces; -1: one line).
        Every number reads back to the same double, so ``Scenario.from_json(s.to_json())``
        is the same scenario."""
        return self._h.json(indent)

    def to_dict(self) -> Dict[str, Any]:
        """The scenario's JSON as a dict (``json.loads(self.to_json())``)."""
        return _json.loads(self.to_json(-1))

    @property
    def text(self) -> str:
        """The text the scenario was parsed from, comments included (for :func:`generate`:
        exactly ``formpursuit generate``'s output)."""
        return self._h.text

    @property
    def name(self) -> str:
        """The scenario's name (``"name"``, else the source file's stem)."""
        return self._h.name

    @property
    def ids(self) -> List[int]:
        """The drone ids, ascending (the order of every per-drone array)."""
        return list(self._h.ids)

    @property
    def seers(self) -> List[int]:
        """The ids of the drones that see the target."""
        return list(self._h.seers)

    @property
    def w(self) -> Dict[int, float]:
        """Each drone's uncertainty w_i (true damping k_i = k_i* + w_i), by id."""
        return dict(zip(self._h.ids, self._h.w))

    @property
    def k_nominal(self) -> Dict[int, float]:
        """Each drone's nominal damping k_i*, by id."""
        return dict(zip(self._h.ids, self._h.k_nominal))

    @property
    def gains(self) -> Dict[str, float]:
        """``{"mu_eta": ..., "mu_theta": ...}``: the estimator gains."""
        return {"mu_eta": self._h.mu_eta, "mu_theta": self._h.mu_theta}

    @property
    def edges(self) -> List[Tuple[int, int, float]]:
        """The graph's links as (from, to, weight): drone ``to`` hears drone ``from``."""
        return list(self._h.edges)

    @property
    def simulation(self) -> Dict[str, float]:
        """The scenario's ``simulation`` block: t_end (s), dt (s), rtol, atol."""
        return dict(self._h.simulation)

    def __len__(self) -> int:
        return len(self._h.ids)

    def __repr__(self) -> str:
        return (f"Scenario(name={self.name!r}, drones={len(self)}, seers={self.seers}, "
                f"mu_eta={self._h.mu_eta!r}, mu_theta={self._h.mu_theta!r})")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self.to_json(-1) == other.to_json(-1)

    # -- edits --------------------------------------------------------------------------
    def copy(self) -> "Scenario":
        """An independent copy (edits of one do not change the other)."""
        return Scenario(_core.parse(self._h.text, self._h.source))

    def edit(self, change) -> "Scenario":
        """Applies ``change(d)`` to the scenario's JSON dict ``d`` (in place) and validates
        the result; returns self. Any field of docs/scenario-format.md may be edited this way.

        Raises:
            ScenarioError: the edited scenario is invalid (the scenario is left unchanged).
        """
        d = self.to_dict()
        change(d)
        self._h = _core.parse(_json.dumps(d), self._h.source)
        return self

    def set_w(self, drone: Union[int, Dict[int, float]], w: Optional[float] = None) -> "Scenario":
        """Sets drone ``drone``'s w_i to ``w``, or, given a dict {id: w}, several; returns self.

        Raises:
            ScenarioError: no drone has that id, or the value is invalid.
        """
        values = dict(drone) if isinstance(drone, dict) else {int(drone): w}
        ids = set(self._h.ids)
        for i in values:
            if i not in ids:
                raise ScenarioError(f"set_w: no drone with id {i} (ids: {sorted(ids)})", "drones")

        def change(d):
            for entry in d["drones"]:
                if entry["id"] in values:
                    entry["w"] = float(values[entry["id"]])
        return self.edit(change)

    def set_gains(self, mu_eta: Optional[float] = None, mu_theta: Optional[float] = None) -> "Scenario":
        """Sets the estimator gains mu_eta and/or mu_theta (None keeps one); returns self.

        Raises:
            ScenarioError: a value is invalid.
        """
        def change(d):
            g = d.setdefault("gains", {})
            if mu_eta is not None:
                g["mu_eta"] = float(mu_eta)
            if mu_theta is not None:
                g["mu_theta"] = float(mu_theta)
        return self.edit(change)

    def save(self, path: PathLike) -> None:
        """Writes :attr:`text` (comments kept; unchanged since parsing or the last edit's
        JSON) to ``path``, atomically."""
        _core.write_file(_os.fspath(path), self._h.text)


def _handle(scenario: Optional[Scenario]) -> "_core.ScenarioHandle":
    if scenario is None:
        return _core.paper()
    if isinstance(scenario, Scenario):
        return scenario._h
    raise TypeError(f"expected a formpursuit.Scenario (or None for the paper scenario), got {type(scenario).__name__}")


def generate(drones: int, seers: int, seed: int = 1, graph: str = "window", undirected: bool = False,
             out: Optional[PathLike] = None) -> Scenario:
    """A large valid scenario for scaling studies (``formpursuit generate``): ``drones`` drones
    circling points of a circle, ``seers`` seers at evenly spaced ids (drone 1 first), k_i* in
    [0.5, 4], |w_i| <= 0.2 k_i*; the same scenario for the same options.

    Args:
        drones: N >= 1.
        seers: 1 <= S <= N.
        seed: SplitMix64 seed, 0 .. 2**64 - 1 (default 1).
        graph: ``"window"`` (i hears i - 1 and 1-2 of i - 5 .. i - 2) or ``"lattice"`` (a cube
            lattice, each drone hearing its lower x, y, z neighbours).
        undirected: every link two-way (one strongly connected component).
        out: also write the scenario text here (atomically).

    Returns:
        The scenario; its :attr:`Scenario.text` is the CLI's output byte for byte.

    Raises:
        UsageError: invalid counts or graph.
    """
    h = _core.generate(int(drones), int(seers), int(seed), graph, bool(undirected))
    if out is not None:
        _core.write_file(_os.fspath(out), h.text)
    return Scenario(h)


# ---------------------------------------------------------------------------------------
# analyze


class Analysis:
    """The result of :func:`analyze`: the design report.

    Attributes:
        text: the readable report, as ``formpursuit analyze`` prints it (docs/report.md).
        json: the JSON report, as ``formpursuit analyze --json -`` prints it.
    """

    def __init__(self, json_text: str, text: str) -> None:
        self.json: str = json_text
        self.text: str = text
        self._dict: Optional[Dict[str, Any]] = None

    def to_dict(self) -> Dict[str, Any]:
        """The JSON report as a dict: equal to ``json.loads`` of ``analyze --json -``."""
        return _json.loads(self.json)

    def __getitem__(self, key: str) -> Any:
        if self._dict is None:
            self._dict = self.to_dict()
        return self._dict[key]

    def keys(self):
        """The report's top-level keys."""
        if self._dict is None:
            self._dict = self.to_dict()
        return self._dict.keys()

    def __repr__(self) -> str:
        first = self.text.splitlines()[0] if self.text else ""
        return f"Analysis({first!r}, keys={list(self.keys())})"


def analyze(scenario: Optional[Scenario] = None, sample_period: Optional[float] = None,
            threads: int = 0) -> Analysis:
    """Synthesises the controller and certifies it (``formpursuit analyze``): Riccati
    solution Theta and gain F, graph assumptions, L1's spectrum and the exact mu_theta
    threshold, each drone's internal model, gains K_i and L_i, closed-loop eigenvalues at
    w = 0 and at the scenario's w_i, regulator-equation residuals and the predicted consensus
    bias. A w_i outside its robustness set is a FAIL in the report, not an error.

    Args:
        scenario: the scenario (default: the paper scenario).
        sample_period: also certify the sampled-data law with this period T in s (model.md
            section 9); default None: no sampled analysis.
        threads: workers of the per-drone certification (0, the default: every core); the
            report is the same for any count.

    Returns:
        :class:`Analysis` (``.to_dict()``, ``.text``, ``.json``).

    Raises:
        ScenarioError, DesignError, UsageError (an invalid sample period).
    """
    j, t = _core.analyze(_handle(scenario), sample_period, int(threads))
    return Analysis(j, t)


# ---------------------------------------------------------------------------------------
# simulate

_QUANTITIES = ("p", "v", "u", "e", "eta", "rhat")


class Run:
    """The result of :func:`simulate`: the trajectory at the output times and the summary.

    Attributes:
        t: output times in s, shape (n,).
        p, v, u, e, eta, rhat: per-drone positions (m), velocities (m/s), control inputs,
            formation-pursuit errors e_i (m), pseudo position estimates eta_i (m) and
            target-position estimates (m), each shape (n, N, 3) (x, y, z last), drones in
            :attr:`ids` order. Read-only views into :attr:`values` (no copies).
        r0: the target's position, shape (n, 3).
        ids: the ids of the N drones in the arrays (``drones_out``; all by default).
        values: every column of the CSV but ``t``, shape (n, 18 N + 3), C order.
        columns: the CSV's column names, ``t`` first.
        summary: the run's summary (dict; the keys of docs/python.md), e.g.
            ``summary["final_error"]``, ``summary["settling_time"]`` (inf if never settled).
        summary_text: the summary as ``formpursuit simulate`` prints it.
        export: what ``export_system`` wrote (dict), or None.
    """

    def __init__(self, raw: Dict[str, Any]) -> None:
        self.t: np.ndarray = raw["t"]
        self.values: np.ndarray = raw["values"]
        self.t.flags.writeable = False
        self.values.flags.writeable = False
        self.ids: List[int] = list(raw["ids"])
        self.columns: List[str] = ["t"] + list(raw["columns"])
        self.summary: Dict[str, Any] = raw["summary"]
        self.summary_text: str = raw["summary_text"]
        self.export: Optional[Dict[str, Any]] = raw["export"]
        n, big_n = self.values.shape[0], len(self.ids)
        per_drone = self.values[:, : 18 * big_n].reshape(n, big_n, 6, 3)  # a view: C order
        for k, q in enumerate(_QUANTITIES):
            setattr(self, q, per_drone[:, :, k, :])
        self.r0: np.ndarray = self.values[:, 18 * big_n: 18 * big_n + 3]

    def to_pandas(self):
        """The trajectory as a pandas DataFrame with exactly the CSV's columns (``t``, then per
        drone ``p<id>_x`` ... ``rhat<id>_z``, then ``r0_x r0_y r0_z``). Needs pandas."""
        pd = _pandas()
        data = np.column_stack([self.t, self.values])
        return pd.DataFrame(data, columns=self.columns)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        s = self.summary
        return (f"Run(scenario={s['scenario']!r}, drones={len(self.ids)}, outputs={len(self)}, "
                f"integrator={s['integrator']!r}, final_error={s['final_error']:.6g}, "
                f"settling_time={s['settling_time']:.6g})")


def simulate(scenario: Optional[Scenario] = None, t_end: Optional[float] = None, dt: Optional[float] = None,
             rtol: Optional[float] = None, atol: Optional[float] = None, method: str = "auto",
             controller: str = "robust", sample_period: Optional[float] = None, coords: str = "physical",
             *, linear_solver: str = "klu", verify: bool = False,
             drones_out: Optional[Union[str, Iterable[int]]] = None, out: Optional[PathLike] = None,
             export_system: Optional[PathLike] = None, threads: int = 0, force: bool = False,
             loss: Optional[float] = None, loss_policy: Optional[str] = None,
             delay_samples: Optional[int] = None, link_seed: Optional[int] = None,
             noise_p: Optional[float] = None, noise_v: Optional[float] = None,
             noise_seed: Optional[int] = None, u_max: Optional[float] = None,
             anti_windup: Optional[str] = None, switch_seed: Optional[int] = None,
             tau: Optional[float] = None, klu_ordering: str = "colamd") -> Run:
    """Simulates the networked closed loop x' = A x (``formpursuit simulate``, model.md
    section 5) from t = 0 to t_end with outputs at 0, dt, 2 dt, ..., t_end. Options left at
    None take the scenario's ``simulation`` block (60 s, 0.05 s, 1e-10, 1e-10 for the paper).

    Args:
        scenario: the scenario (default: the paper scenario).
        t_end: final time in s.
        dt: output interval in s.
        rtol, atol: CVODE's relative and absolute tolerances.
        method: ``"auto"`` (expm up to 300 states, bdf above; sampled: exact up to 1000),
            ``"expm"`` (exact propagator on the loop's block structure), ``"bdf"`` or
            ``"adams"`` (CVODE).
        controller: ``"robust"`` (the paper's IMC protocol) or ``"feedforward"`` (the
            non-robust baseline of model.md section 8; physical coordinates only).
        sample_period: the sampled-data law with period T in s (model.md section 9); any dt
            and t_end: a row between samples is the state at t under the input held since
            floor(t / T) T.
        coords: ``"physical"`` or ``"error"`` (integrate the error system of section 6; the
            outputs are physical quantities either way).
        linear_solver: CVODE's Newton solver, ``"klu"`` or ``"gmres"``.
        klu_ordering: KLU's fill-reducing ordering (the CLI's ``--klu-ordering``):
            ``"colamd"`` (SUNDIALS' default, the same bits as before the option) or ``"amd"``,
            whose analysis workspace is about 4x smaller (the run's peak may then be KLU's
            factorisation: docs/performance.md section 15) but which pivots differently, so
            the trajectory differs in the last digits, within the integrator's tolerance. ``"amd"`` with ``linear_solver="gmres"`` or
            ``method="expm"`` is a UsageError (they factor nothing with KLU).
        verify: also propagate exactly and report the relative error in
            ``summary["verification"]``.
        drones_out: the drones in the arrays and the CSV: ids (e.g. ``[1, 3]``), ``"none"``
            or ``[]`` for none; default all.
        out: also write the CSV (round-trip exact numbers) here, atomically.
        export_system: also write the run's A.mtx, x0.txt, times.txt (and, up to 3000 states,
            reference.txt) into this directory; not with sample_period.
        threads: workers of the per-drone certification (0: every core).
        force: run a design that is not certified (a failing nominal check of analyze);
            the run is then labelled UNCERTIFIED: ``summary["certified"]`` is False and
            ``summary["nominal_failures"]`` names the failing checks (the CLI's ``--force``).
        loss, loss_policy, delay_samples, link_seed: unreliable links of the sampled law
            (model.md section 11; the CLI's ``--loss``, ``--loss-policy`` ``"omit"|"hold"``,
            ``--delay-samples``, ``--link-seed``), overriding the scenario's ``links`` block.
        noise_p, noise_v, noise_seed: sensor noise of the sampled law in m and m/s (model.md
            section 12; ``--noise-p``, ``--noise-v``, ``--noise-seed``), overriding ``noise``.
        u_max: every drone's actuator limit in m/s^2 per axis (the CLI's ``--u-max``;
            ``float("inf")`` switches the file's limits off); the drone receives sat(u_i)
            (docs/flight-loop.md). ``summary["saturated_fraction"]`` and
            ``summary["last_saturation_time"]`` report it.
        anti_windup: ``"none"`` or ``"observer"`` (the CLI's ``--anti-windup``: the
            controller gains Lambda_i (sat(u_i) - u_i), docs/flight-loop.md section 2).
        switch_seed: the seed of a random switching signal (model.md section 10; the CLI's
            ``--switch-seed``), overriding ``switching.random.seed``; a UsageError unless the
            scenario has random switching.
        tau: every drone's inner-loop lag in s (the CLI's ``--tau``, model.md section 12):
            tau a_i' = sat(u_i) - a_i, v_i' = -k_i v_i + a_i, overriding the scenario's
            ``inner_loop.tau`` and drones' ``tau``; ``0`` switches the lag off
            (docs/flight-loop.md section 5).

    Returns:
        :class:`Run`. A diverging run (some w_i outside its robustness set) is a result
        (``summary["diverged"]``), not an error.

    Raises:
        UsageError: an invalid option. ScenarioError, DesignError: from the design (also a
            design that is not certified, unless ``force``).
        NumericalError: the integrator failed on a stable network.
        KeyboardInterrupt: Ctrl-C during the run (no CSV is left behind).
    """
    if isinstance(drones_out, str):
        ids = [] if drones_out == "none" else [int(x) for x in drones_out.split(",")]
    elif drones_out is None:
        ids = None
    else:
        ids = [int(x) for x in drones_out]
    raw = _core.simulate(_handle(scenario), t_end, dt, rtol, atol, method, linear_solver, controller,
                         sample_period, coords, bool(verify), ids, _path(out),
                         None if export_system is None else _os.fspath(export_system), int(threads),
                         bool(force), loss, loss_policy, delay_samples, link_seed, noise_p, noise_v,
                         noise_seed, None if u_max is None else float(u_max), anti_windup,
                         switch_seed, None if tau is None else float(tau), klu_ordering)
    return Run(raw)


# ---------------------------------------------------------------------------------------
# tables: robust, sweep, montecarlo


class _Table:
    """A result with CSV rows in memory: ``columns`` and ``values`` (rows x columns)."""

    columns: List[str]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """One column of :attr:`values` by its CSV name (a view)."""
        return self.values[:, self.columns.index(name)]

    def to_pandas(self):
        """The rows as a pandas DataFrame with exactly the CSV's columns. Needs pandas."""
        return _pandas().DataFrame(self.values, columns=list(self.columns))


class Robust(_Table):
    """The result of :func:`robust`: each drone's robustness set W_i as intervals.

    Attributes:
        columns: ``drone, w_lo, w_hi, margin, w_at_margin`` (the ``--out`` CSV's).
        values: one row per interval (float array; ``drone`` holds the id).
        intervals: {id: [(w_lo, w_hi, margin, w_at_margin), ...]} for every drone.
        text: the summary as ``formpursuit robust`` prints it.
        w_min, w_max: the search range.
    """

    def __init__(self, handle, ids: Sequence[int], w_min: float, w_max: float) -> None:
        self._h = handle
        self.w_min, self.w_max = w_min, w_max
        self.text: str = handle.text()
        cols, vals = _core.csv_table(handle.intervals_csv())
        self.columns, self.values = list(cols), vals
        self.intervals: Dict[int, List[Tuple[float, float, float, float]]] = {i: [] for i in ids}
        for row in vals:
            self.intervals[int(row[0])].append(tuple(float(x) for x in row[1:]))

    def intervals_csv(self) -> str:
        """The ``--out`` CSV text."""
        return self._h.intervals_csv()

    def curve(self, points: int = 2001) -> Tuple[np.ndarray, np.ndarray]:
        """The abscissa of every drone's Abar_ci(w) on ``points`` equally spaced w from w_min
        to w_max (``--curve``): (w of shape (points,), abscissa of shape (points, N)).

        Raises:
            UsageError: unless 2 <= points <= 10,000,000.
        """
        _core.check_curve_points(int(points))
        cols, vals = _core.csv_table(self._h.curve_csv(int(points)))
        return vals[:, 0], vals[:, 1:]

    def curve_csv(self, points: int = 2001) -> str:
        """The ``--curve`` CSV text (``w,abscissa_<id>...``)."""
        _core.check_curve_points(int(points))
        return self._h.curve_csv(int(points))

    def __repr__(self) -> str:
        return f"Robust(w in [{self.w_min:g}, {self.w_max:g}], intervals={self.intervals})"


def robust(scenario: Optional[Scenario] = None, w_min: float = -100.0, w_max: float = 100.0,
           out: Optional[PathLike] = None, curve: Optional[PathLike] = None,
           curve_points: int = 2001) -> Robust:
    """Each drone's robustness set W_i = { w in [w_min, w_max] : Abar_ci(w) Hurwitz } as a
    union of intervals (``formpursuit robust``; the exact crossing method of
    docs/robustness.md: endpoints polished to 1e-10, margin = the largest -abscissa).

    Args:
        scenario: the scenario (default: the paper scenario).
        w_min, w_max: the search range (default -100 .. 100).
        out: also write the intervals CSV here.
        curve: also write the abscissa curve CSV (``curve_points`` points) here.
        curve_points: points of ``curve`` (default 2001, 2 .. 10,000,000).

    Returns:
        :class:`Robust`.

    Raises:
        UsageError: an invalid range or point count. ScenarioError, DesignError.
    """
    _core.check_curve_points(int(curve_points))
    h = _handle(scenario)
    r = Robust(_core.robust(h, float(w_min), float(w_max)), h.ids, float(w_min), float(w_max))
    if out is not None:
        _core.write_file(_os.fspath(out), r.intervals_csv())
    if curve is not None:
        _core.write_file(_os.fspath(curve), r.curve_csv(curve_points))
    return r


class Sweep(_Table):
    """The result of :func:`sweep`: one row per value, the ``--out`` CSV's columns.

    Attributes:
        columns: ``value, abscissa_<id>..., network_abscissa, stable`` (+ ``final_error,
            settling_time, peak_u, converged, rms_error, saturated_fraction`` with simulate;
            + the radii for ``param="T"``).
        values: the rows (float array; ``stable`` is 1.0 or 0.0).
        stable_points: how many values are stable.
        largest_stable_period: for ``param="T"``, the largest stable sample period (inf if
            none up to 100 s); else None.
        rank, ranks: this process's rank and the number of ranks (0 and 1 unless an MPI
            launcher started it: docs/python.md "MPI"); only rank 0 (``root``) holds the rows.
    """

    def __init__(self, raw: Dict[str, Any], param: str) -> None:
        self.param = param
        self.columns = list(raw["columns"])
        self.values = raw["values"]
        self.stable_points: int = raw["stable_points"]
        self.largest_stable_period: Optional[float] = raw["largest_stable_period"]
        self.resumed: int = raw["resumed"]
        self.root: bool = raw["root"]
        self.rank: int = raw["rank"]
        self.ranks: int = raw["ranks"]

    def __repr__(self) -> str:
        return f"Sweep(param={self.param!r}, points={len(self.values)}, stable_points={self.stable_points})"


def sweep(scenario: Optional[Scenario], param: str, start, stop: Optional[float] = None,
          count: Optional[int] = None, simulate: bool = False, out: Optional[PathLike] = None,
          resume: bool = False, force: bool = False, anti_windup: Optional[str] = None) -> Sweep:
    """Sweeps one parameter over ``count`` equally spaced values from ``start`` to ``stop``
    (both included; the CLI's --from, --to, --count) and evaluates at each every drone's
    abscissa of Abar_ci(w_i), the network abscissa and stable = (network abscissa < 0)
    (``formpursuit sweep``). ``sweep(s, param, values)`` with a sequence (a list, a NumPy
    array) sweeps exactly those values, in their order: any finite numbers, not only a grid
    (the CLI's --values). Value k of the grid is start + (stop - start) k / (count - 1),
    exactly stop for the last.

    Args:
        scenario: the scenario (None: the paper scenario).
        param: ``"w_<id>"`` (one drone's w_i), ``"w"`` (every w_i), ``"mu_eta"``,
            ``"mu_theta"``, ``"T"`` (the sample period: spectral radii of the sampled loop),
            ``"loss"``, ``"delay"``, ``"sigma_p"`` (the sampled law's links and noise),
            ``"period"`` (a periodic switching schedule rescaled to each period, every
            interval in proportion: columns ``rho_eta``, ``rho_theta`` appended),
            ``"dwell"`` (random switching's dwell time; needs simulate), ``"tau"`` (every
            drone's inner-loop lag: abscissae of Abar_ci(w_i, tau), model.md section 12) or
            ``"u_max"`` (every drone's actuator limit in m/s^2, > 0, ``math.inf`` for none;
            needs simulate: each point runs ``simulate(u_max=V)``; the abscissae are the base
            scenario's linear certificate, the same at every point).
        start, stop: the first and last value (or ``start`` = the sequence of values, 1 ..
            1,000,000 of them).
        count: number of values, 1 .. 1,000,000.
        simulate: also simulate every point (final_error, settling_time, peak_u, converged,
            rms_error, saturated_fraction).
        out: also append the CSV here as points finish.
        resume: complete an interrupted ``out`` instead of starting over.
        force: with simulate, run a base design that is not certified (otherwise refused with
            DesignError, as by :func:`simulate`) and simulate points whose design is not
            certified (the CLI's --force).
        anti_windup: with simulate, the runs' anti-windup scheme (``"none"`` or
            ``"observer"``), overriding the file's limits.anti_windup (the CLI's
            ``--anti-windup``; docs/flight-loop.md).

    Returns:
        :class:`Sweep`.

    Raises:
        UsageError, ScenarioError, DesignError; KeyboardInterrupt on Ctrl-C (``out`` then
        holds every finished row: complete it with resume=True).
    """
    values: List[float] = []
    if stop is None and count is None and np.ndim(start) == 1:
        values = [float(x) for x in np.asarray(start, dtype=float)]
        if not values:
            raise UsageError("sweep: values is empty")
        start, stop, count = values[0], values[-1], len(values)
    elif stop is None or count is None:
        raise TypeError("sweep: give start, stop and count, or one sequence of values")
    raw = _core.sweep(_handle(scenario), str(param), float(start), float(stop), int(count), bool(simulate),
                      _path(out), bool(resume), bool(force), values, anti_windup)
    return Sweep(raw, str(param))


class MonteCarlo(_Table):
    """The result of :func:`montecarlo`: one row per sample, the ``--out`` CSV's columns.

    Attributes:
        columns: ``sample, w_<id>..., mu_eta, mu_theta, abscissa_<id>..., network_abscissa,
            stable`` (+ ``final_error, settling_time, peak_u, converged, rms_error,
            saturated_fraction`` with simulate).
        values: the rows (float array; ``sample`` holds the index, ``stable`` 1.0 or 0.0).
        summary: P(stable) with its 95 % Wilson interval, the 5/50/95 % quantiles of the
            network margin, the worst sample and its parameters (dict); with simulate also
            ``runs``, ``converged``, ``p_converged`` and ``converged_wilson_interval`` (the
            runs' P(converged), model.md section 11; None without simulate, ``runs`` 0),
            ``rms_error_mean``, ``rms_error_sd``, ``rms_error_interval`` (the 95 %
            confidence interval of the mean; None below 2 runs; over the finite values,
            ``rms_error_diverged`` counts the runs with rms_error inf) and ``rms_error_per_sigma_p``
            (the mean per unit ``noise.sigma_p`` where the loop is linear in its noise: a
            noise block, no actuator limit; else None);
            None on the ranks other than 0 of an MPI run.
        rank, ranks: this process's rank and the number of ranks (0 and 1 unless an MPI
            launcher started it: docs/python.md "MPI"); only rank 0 (``root``) holds the rows.
    """

    def __init__(self, raw: Dict[str, Any]) -> None:
        self.columns = list(raw["columns"])
        self.values = raw["values"]
        self.summary: Optional[Dict[str, Any]] = raw["summary"]
        self.root: bool = raw["root"]
        self.rank: int = raw["rank"]
        self.ranks: int = raw["ranks"]

    @property
    def p_stable(self) -> Optional[float]:
        """The share of stable samples (None on the ranks other than 0 of an MPI run)."""
        return self.summary["p_stable"] if self.summary is not None else None

    @property
    def p_converged(self) -> Optional[float]:
        """The share of converged runs (with simulate; None without, or on ranks other than 0)."""
        return self.summary["p_converged"] if self.summary is not None else None

    def __repr__(self) -> str:
        if self.summary is None:
            return f"MonteCarlo(rank={self.rank} of {self.ranks}: the rows are rank 0's)"
        s = self.summary
        return (f"MonteCarlo(samples={s['samples']}, p_stable={s['p_stable']:.6g}, "
                f"wilson_interval=({s['wilson_interval'][0]:.6g}, {s['wilson_interval'][1]:.6g}))")


def montecarlo(scenario: Optional[Scenario], samples: int, seed: int = 1, w_dist: Optional[str] = None,
               mu_eta_dist: Optional[str] = None, mu_theta_dist: Optional[str] = None, threads: int = 0,
               simulate: bool = False, out: Optional[PathLike] = None, resume: bool = False,
               force: bool = False, loss_dist: Optional[str] = None,
               vary_seeds: bool = False, tau_dist: Optional[str] = None,
               u_max_dist: Optional[str] = None, anti_windup: Optional[str] = None) -> MonteCarlo:
    """Monte Carlo over the uncertain parameters (``formpursuit montecarlo``): per sample k
    draw each drone's w_i, mu_eta and mu_theta, evaluate every drone's abscissa, the network
    abscissa and stable. Row k depends only on (seed, k): the same rows for any thread count.

    Args:
        scenario: the scenario (None: the paper scenario).
        samples: number of samples, 1 .. 100,000,000.
        seed: random seed, 0 .. 2**64 - 1 (default 1).
        w_dist, mu_eta_dist, mu_theta_dist: DIST = ``"uniform:LO:HI"``, ``"normal:MEAN:SD"``
            or ``"fixed:V"``; None keeps the scenario's value.
        threads: worker threads (0, the default: every core).
        simulate: also simulate every sample (slow): final_error, settling_time, peak_u, converged,
            rms_error, saturated_fraction.
        out: also append the CSV here as rows finish (with its digest file FILE.digest).
        resume: complete an interrupted ``out`` instead of starting over.
        force: with simulate, run a base design that is not certified (otherwise refused with
            DesignError, as by :func:`simulate`) and simulate samples whose design is not
            certified (the CLI's --force).
        loss_dist: DIST of links.loss per sample (``"fixed:P"`` or ``"uniform:LO:HI"`` within
            [0, 1]; the CLI's ``--loss-dist``); needs simulate and simulation.sample_period.
        vary_seeds: sample k runs with link and noise seeds derived from (seed, k) (the CLI's
            ``--vary-seeds``; with simulate); on a scenario with random switching also its
            switching seed (a last column ``switch_seed``). A switching scenario is designed
            on its reference graph, as :func:`simulate` does.
        tau_dist: DIST of every drone's inner-loop lag tau in s per sample (``"fixed:S"`` or
            ``"uniform:LO:HI"``, values >= 0; the CLI's ``--tau-dist``, model.md section 12):
            the abscissae are those of Abar_ci(w_i, tau); a column ``tau``.
        u_max_dist: DIST of every drone's actuator limit in m/s^2 per axis per sample
            (``"fixed:A"`` or ``"uniform:LO:HI"``, values > 0; the CLI's ``--u-max-dist``,
            model.md section 12); needs simulate: sample k runs ``simulate(u_max=A_k)``, the
            abscissae are the linear loop's; a column ``u_max``.
        anti_windup: with simulate, the runs' anti-windup scheme (``"none"`` or
            ``"observer"``), overriding the file's limits.anti_windup (the CLI's
            ``--anti-windup``).

    Returns:
        :class:`MonteCarlo`.

    Raises:
        UsageError, ScenarioError, DesignError; KeyboardInterrupt on Ctrl-C within a second
        (``out`` then holds every finished row: complete it with resume=True).
    """
    raw = _core.montecarlo(_handle(scenario), int(samples), int(seed), w_dist or "", mu_eta_dist or "",
                           mu_theta_dist or "", int(threads), bool(simulate), _path(out), bool(resume),
                           bool(force), loss_dist or "", bool(vary_seeds), tau_dist or "", u_max_dist or "",
                           anti_windup)
    return MonteCarlo(raw)
