"""The ``Case``: a validated case file and the library objects built from it."""
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sharpfmu.beam.loads import Gravity, assemble_loads, engine_loads
from sharpfmu.beam.model import BeamModel
from sharpfmu.beam.params import BeamParams, StaticStart
from sharpfmu.beam.static import NewtonSettings
from sharpfmu.uvlm.params import UVLMDocument
from sharpfmu.master.case.aero import Aero, parse_aero
from sharpfmu.master.case.boundary import NO_BOUNDARY, Boundary, parse_boundary
from sharpfmu.master.case.engines import parse_engine
from sharpfmu.master.case.flight import SECTIONS as FLIGHT_SECTIONS, Flight, parse_flight
from sharpfmu.master.case.histories import parse_histories
from sharpfmu.master.case.loads import parse_gravity, parse_load
from sharpfmu.master.case.masses import parse_lumped_mass
from sharpfmu.master.case.reader import CaseError, Table
from sharpfmu.master.case.sections import parse_section
from sharpfmu.master.case.structure import Structure, build_structure
from sharpfmu.master.case.surfaces import parse_surfaces
from sharpfmu.master.case.symmetry import check_half_model, cut_on_plane
from sharpfmu.master.case.study import DynamicSettings, Study, parse_study
from sharpfmu.master.settings import tip_node


AERO_STUDIES = ("aero_steady", "aero_unsteady")  # the study kinds that never solve the beam
# top-level tables of a case file, in the order they are read
SECTIONS = ("case", "structure", "sections", "points", "beams", "lumped_masses", "engines", "boundary",
            "histories", "loads", "gravity", "surfaces", "aero", "study") + FLIGHT_SECTIONS


@dataclass(frozen=True)
class Case:
    """A structural case. Build the solver inputs with ``beam_model()`` and ``beam_loads(t)``, the
    beam unit's parameters with ``beam_params(step_size)``.

    ``structure``: numbered nodes/elements and node names; ``lumped_masses``: LumpedMass
    tuple; ``engines``: Engine tuple (follower thrust forces);
    ``boundary``: clamped nodes or free-flight reference node (NO_BOUNDARY: none, an aero-only
    case, as a beam without a section: ``require_beam``); ``loads``: NodalLoad
    tuple (sharpfmu.beam.loads); ``histories``: {name: history with ``factor(t)``}; ``gravity``; ``study``;
    ``surfaces``: sharpfmu.uvlm Surface tuple, ``controls``: their control names (input order),
    ``aero``: flight condition and UVLM settings (None without surfaces).
    """
    name: str
    description: str
    path: Path | None
    structure: Structure
    lumped_masses: tuple
    engines: tuple
    boundary: Boundary
    loads: tuple
    histories: dict
    gravity: Gravity
    study: Study
    surfaces: tuple = ()
    controls: tuple = ()
    aero: Aero | None = None
    flight: Flight = Flight()

    @classmethod
    def from_toml(cls, path):
        """Read and validate the case file at ``path`` (with its ``[case] base`` merged in)."""
        path = Path(path)
        return cls.from_dict(read_document(path), default_name=path.stem, path=path)

    @classmethod
    def from_string(cls, text, default_name="case"):
        """Read and validate case-file text (TOML)."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CaseError(f"case: not valid TOML: {exc}") from None
        return cls.from_dict(data, default_name=default_name)

    @classmethod
    def from_dict(cls, data, default_name="case", path=None):
        """Validate a parsed TOML document."""
        root = Table(data)
        root.allow(SECTIONS)
        head = root.table("case", {})
        name = head.string("name", default_name)
        description = head.string("description", "")
        head.string("units", "SI", choices=("SI",))
        head.done()
        sections = {}
        for sec_name, t in root.tables("sections").items():
            sections[sec_name] = parse_section(t)
        structure = build_structure(root, sections)
        histories = parse_histories(root)
        surfaces, controls = parse_surfaces(root, structure)
        boundary = parse_boundary(root.table("boundary"), structure) if root.has("boundary") else NO_BOUNDARY
        case = cls(name=name, description=description, path=path, structure=structure,
                   lumped_masses=tuple(parse_lumped_mass(t, structure) for t in root.table_list("lumped_masses")),
                   engines=tuple(parse_engine(t, structure) for t in root.table_list("engines")),
                   boundary=boundary,
                   loads=tuple(parse_load(t, structure, histories) for t in root.table_list("loads")),
                   histories=histories, gravity=parse_gravity(root), study=parse_study(root, boundary.free_flight),
                   surfaces=surfaces, controls=controls, aero=parse_aero(root, surfaces, structure.R0_a))
        case = replace(case, flight=parse_flight(root, case))
        root.done()
        moving = case.study.aero_unsteady.control if case.study.aero_unsteady else None
        if moving is not None and moving.name not in case.controls:
            raise CaseError(f"study.aero_unsteady.control.name: {moving.name!r} is not a control of the surfaces "
                            f"(controls: {list(case.controls)})")
        for kind in case.study.run:
            if kind not in AERO_STUDIES:
                case.require_beam(f"study.run has {kind!r}, which solves the beam")
        if case.symmetry:
            check_half_model(case)
            case = cut_on_plane(case)
        return case

    @property
    def symmetry(self):
        """A half model, mirrored in the plane y_a = 0 (``[aero] symmetry``; master.case.symmetry)."""
        return self.aero is not None and self.aero.symmetry

    def require_beam(self, what):
        """CaseError naming the first missing key of a beam solve (a beam's section, [boundary]) that
        ``what`` needs; an aero-only case (its surfaces and an aero study) has neither."""
        missing = ([f"beams.{self.structure.lines_only[0]}.section"] if self.structure.lines_only else []) + (
            ["boundary"] if self.boundary is NO_BOUNDARY else [])
        if missing:
            raise CaseError(f"{missing[0]}: missing: {what} (only the aero studies run on a beam without a "
                            f"section or a case without [boundary])")

    def node(self, ref):
        """Global node index of a reference such as ``"wing.end"`` or ``"hub"``."""
        return self.structure.node(ref)

    def beam_model(self, sigma=None):
        """The BeamModel with the flexibility parameter ``sigma`` applied (BeamModel.scaled;
        default: structure.stiffness_scale)."""
        return self._unscaled_model().scaled(self.structure.stiffness_scale if sigma is None else sigma)

    def _unscaled_model(self):
        self.require_beam("the beam model needs it")
        s = self.structure
        return BeamModel(R0_a=s.R0_a, connectivity=s.connectivity, y_ref_a=s.y_ref_a, S=s.S, M_cs=s.M_cs,
                         lumped=self.lumped_masses, clamped=self.boundary.nodes, name=self.name,
                         sigma_scaled=s.sigma_scaled, symmetry=self.symmetry)

    def beam_loads(self, t=None, thrust=None):
        """BeamLoads at time ``t`` [s] (loads times their history factors; None: full loads),
        with the engines' follower thrust (``thrust`` [N] per engine, default nominal)."""
        loads = assemble_loads(self.loads, self.gravity, self.histories, self.structure.n_nodes, t)
        if not self.engines:
            return loads
        return replace(loads, follower_B=loads.follower_B + self.engine_loads(thrust))

    def engine_loads(self, thrust=None):
        """Follower force/moment (n_nodes, 6) of the engines for ``thrust`` [N] per engine (default nominal)."""
        thrust = [e.thrust for e in self.engines] if thrust is None else thrust
        return engine_loads(self.engines, thrust, self.structure.n_nodes)

    def beam_params(self, step_size, tip=None):
        """The beam unit's BeamParams (sharpfmu.beam.params): the unscaled model and the case's sigma,
        loads, histories, engines, gravity, the Newmark settings of [study.dynamic] (its defaults
        without one), the static start of [study.static]; ``step_size`` [s] the communication step,
        ``tip`` a node reference (default: sharpfmu.master.settings.tip_node)."""
        dynamic = self.study.dynamic or DynamicSettings(dt=step_size, t_end=step_size)
        static = self.study.static
        return BeamParams(model=self._unscaled_model(), sigma=self.structure.stiffness_scale,
                          free_flight=self.boundary.free_flight, loads=self.loads, histories=self.histories,
                          engines=self.engines, gravity=self.gravity,
                          newmark=dynamic.newmark(),
                          static_start=StaticStart(False, static.load_steps,
                                                   NewtonSettings(static.tolerance, static.max_iterations)),
                          tip_node=tip_node(self, tip), step_size=step_size)

    def uvlm_params(self):
        """sharpfmu.uvlm UVLMParams of the surfaces on the reference beam nodes (case's [aero])."""
        return self.aero.uvlm_params(self.surfaces, self.structure.R0_a)

    def uvlm_document(self, step_size):
        """sharpfmu.uvlm UVLMDocument, the uvlm FMU's model data: ``uvlm_params()``, the control
        names and [controls.NAME] trims, [aero] steady_start and the communication step ``step_size`` [s]
        (sharpfmu.master.build.communication_step)."""
        return UVLMDocument(name=self.name, params=self.uvlm_params(), step_size=step_size,
                            controls=self.controls, delta_trim=tuple(c.trim for c in self.flight.controls),
                            steady_start=self.aero.steady_start)

    def total_mass(self):
        """Beam mass (sum of m L per element) plus lumped masses [kg]."""
        s = self.structure
        lengths = np.linalg.norm(s.R0_a[s.connectivity[:, -1]] - s.R0_a[s.connectivity[:, 0]], axis=1)
        return float(np.sum(s.M_cs[:, 0, 0] * lengths) + sum(lm.mass for lm in self.lumped_masses))


def load_case(path):
    """Read and validate the case file at ``path`` (same as ``Case.from_toml``)."""
    return Case.from_toml(path)


def read_document(path, _chain=()):
    """The case file (TOML) at ``path`` as one dict. ``[case] base = "other.toml"`` (relative to
    this file) reads that case first and merges this one over it: tables merge key by key,
    everything else (values, arrays, arrays of tables) replaces the base's."""
    path = Path(path).resolve()
    if path in _chain:
        raise CaseError(f"{path}: case.base: the bases form a cycle ({' -> '.join(p.name for p in _chain + (path,))})")
    try:
        text = path.read_text()
    except OSError as exc:
        raise CaseError(f"{path}: cannot read the case file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}") from None
    base = data.get("case", {}).pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise CaseError(f"{path}: case.base: expected a file name, got {base!r}")
    return _merged(read_document(path.parent / base, _chain + (path,)), data)


def _merged(base, over):
    out = dict(base)
    for key, value in over.items():
        both_tables = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = _merged(out[key], value) if both_tables else value
    return out
