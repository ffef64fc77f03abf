"""Robot models from URDF files: load, validate, extract the kinematic chain base -> end effector.

``load_robot(urdf, end_effector)`` takes a path to any URDF file, or the NAME of a built-in robot,
``assets/robots/NAME.urdf`` (:func:`builtin_robots` lists them: ``ur5e``, ``panda``). The assets
folder is found from this file's location: ``<repo>/assets/robots`` with ``<repo>`` the folder
holding the ``paraservo_viz`` package (a source checkout or an editable install), else
``$PARASERVO_ROBOTS`` if set; :func:`robots_dir` gives the one found. ``example-robot-data:NAME``
(``panda``, ``ur5``) names a URDF of the optional ``example-robot-data`` package
(``pip install 'paraservo-viz[robots]'``), found by :func:`example_robot_data_dir`.

Mesh files: :func:`mesh_path` resolves ``package://PKG/rel/path`` (and relative or ``file://`` names)
through the roots of :func:`package_roots`: ``$ROS_PACKAGE_PATH``, the example-robot-data share
folder, the URDF's own folder and its parents; a root holds ``PKG/`` or is itself named ``PKG``.
:func:`filename_handler` wraps it for yourdfpy (the app loads the meshes with it).

Only the kinematics is read (yourdfpy with ``build_scene_graph=False, load_meshes=False``): mesh
files, ``package://`` ones included, are neither resolved nor loaded here (the app's 3D view loads
them). q follows yourdfpy's actuated-joint order (the URDF's joint order, fixed and mimic joints
left out), in rad (revolute, continuous) or m (prismatic).

Checks, each a one-line :class:`~paraservo_viz.errors.ScenarioError` on the scenario's key path:
``robot.urdf`` (no such robot or file, unreadable or not a URDF, not a tree, unsupported joint:
floating, planar, a mimic joint on the path, zero axis, non-unit prismatic axis, a non-finite origin
anywhere - joints, links' visuals, collisions, inertials -,
limits NaN / infinite / lower > upper, negative velocity limit), ``robot.end_effector`` (not a link of the file),
``robot.q0`` (wrong length, NaN or infinite entry, beyond a joint's position limit).
A velocity limit of 0 (some files use it for "unspecified") counts as absent.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import io
import logging
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.kernels import FloatArray
from ..errors import ScenarioError
from ..inputs import LIMITS, check_input_path, describe, printable, read_input
from .kinematics import JOINT_TYPES, KinematicChain
from .urdf_checks import Names, check_finite_origins, check_graph, check_path, check_vectors, names_of, parse_xml

#: Environment variable naming an extra folder of built-in ``NAME.urdf`` files.
ROBOTS_ENV = "PARASERVO_ROBOTS"
#: URDF files larger than this are refused before parsing.
MAX_URDF_BYTES = LIMITS["urdf"][0]
#: Tolerance [rad or m] on q0 against a position limit (values read from text files).
LIMIT_TOLERANCE = 1e-9
#: Environment variable listing package roots (os.pathsep-separated), as in ROS.
PACKAGE_PATH_ENV = "ROS_PACKAGE_PATH"
#: ``robot.urdf`` prefix naming a URDF of the optional example-robot-data package.
EXAMPLE_ROBOT_DATA = "example-robot-data"
#: example-robot-data's URDFs, relative to its ``share/example-robot-data/robots`` folder.
EXAMPLE_ROBOTS = {"panda": "panda_description/urdf/panda.urdf", "ur5": "ur_description/urdf/ur5_robot.urdf"}
#: How many parent folders of a URDF are searched for ``package://`` packages.
PARENT_LEVELS = 6
_ROBOTS_SHARE = ("share", EXAMPLE_ROBOT_DATA, "robots")


def robots_dir() -> Path | None:
    """The folder of the built-in robots (module docstring), or None if none is found."""
    here = Path(__file__).resolve().parents[2] / "assets" / "robots"
    if here.is_dir():
        return here
    env = os.environ.get(ROBOTS_ENV)
    if env and Path(env).is_dir():
        return Path(env)
    return None


def builtin_robots() -> tuple[str, ...]:
    """Names of the built-in robots (``assets/robots/NAME.urdf``), sorted."""
    folder = robots_dir()
    return tuple(sorted(p.stem for p in folder.glob("*.urdf"))) if folder else ()


def example_robot_data_dir() -> Path | None:
    """example-robot-data's ``share/example-robot-data/robots`` folder, or None if the package is
    not installed. Found without importing it: the distribution's files (a cmeel wheel installs them
    under ``site-packages/cmeel.prefix``), the ancestors of its ``example_robot_data`` module, then
    ``sys.prefix/share`` (a conda or system install)."""
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
        candidates.append(Path(str(dist.locate_file(Path("cmeel.prefix", *_ROBOTS_SHARE)))))
    except importlib.metadata.PackageNotFoundError:
        pass
    try:
        spec = importlib.util.find_spec("example_robot_data")  # a top-level name: nothing is imported
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.origin:
        candidates += [parent.joinpath(*_ROBOTS_SHARE) for parent in Path(spec.origin).parents[:6]]
    candidates.append(Path(sys.prefix).joinpath(*_ROBOTS_SHARE))
    return next((c for c in candidates if c.is_dir()), None)


def is_robot_name(urdf: str) -> bool:
    """True for a robot NAME (a built-in, or ``example-robot-data:NAME``), False for a file path."""
    return urdf in builtin_robots() or urdf.startswith(f"{EXAMPLE_ROBOT_DATA}:")


def _example_robot(text: str, where: str) -> Path:
    """``example-robot-data:NAME`` -> the package's URDF, or a one-line ScenarioError."""
    name = text.split(":", 1)[1]
    if name not in EXAMPLE_ROBOTS:
        known = ", ".join(f"{EXAMPLE_ROBOT_DATA}:{n}" for n in EXAMPLE_ROBOTS)
        raise ScenarioError(
            where, f"unknown example-robot-data robot ({describe(name)} after the colon; known: {known})"
        )
    folder = example_robot_data_dir()
    if folder is None:
        raise ScenarioError(where, f"{text} needs the example-robot-data package: pip install 'paraservo-viz[robots]'")
    path = folder / EXAMPLE_ROBOTS[name]
    if not path.is_file():
        raise ScenarioError(where, f"{text}: {path} is missing from the installed example-robot-data")
    return path


def package_roots(urdf_path: str | os.PathLike[str] | None = None) -> list[Path]:
    """The folders searched for ``package://PKG/...``, in order: each ``$ROS_PACKAGE_PATH`` entry,
    example-robot-data's ``share`` and ``share/example-robot-data/robots`` folders (if installed),
    the URDF's folder and its parents (:data:`PARENT_LEVELS` of them). Folders that do not exist
    are left out."""
    roots = [Path(p).expanduser() for p in os.environ.get(PACKAGE_PATH_ENV, "").split(os.pathsep) if p.strip()]
    erd = example_robot_data_dir()
    if erd is not None:
        roots += [erd.parents[1], erd]
    if urdf_path is not None:
        folder = Path(urdf_path).expanduser().resolve().parent
        roots += [folder, *folder.parents[:PARENT_LEVELS]]
    seen: set[Path] = set()
    out = []
    for r in roots:
        if r not in seen and r.is_dir():
            seen.add(r)
            out.append(r)
    return out


def mesh_path(filename: str, urdf_path: str | os.PathLike[str], server_files: bool = True) -> Path | None:
    """The file a URDF ``<mesh filename=...>`` names, or None if it does not exist.

    ``package://PKG/rel`` is ``R/PKG/rel`` (or ``R/rel`` when R is named PKG) for the first root R of
    :func:`package_roots` where that file exists (``rel`` may not leave the package folder);
    ``file://ABS`` and absolute paths are taken as they are; other names are relative to the URDF's
    folder. ``server_files=False`` (a URDF uploaded from a browser): only ``package://`` names, found in
    ``$ROS_PACKAGE_PATH`` and example-robot-data (never beside the URDF, no absolute or relative path).
    A device, FIFO or file over the mesh limit counts as missing."""
    if filename.startswith("package://"):
        pkg, _, rel = filename[len("package://") :].partition("/")
        if not pkg or not rel:
            return None
        for root in package_roots(urdf_path if server_files else None):
            folder = root if root.name == pkg else root / pkg
            candidate = (folder / rel).resolve()
            if _usable_mesh(candidate) and candidate.is_relative_to(folder.resolve()):
                return candidate
        return None
    if not server_files:
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    path = Path(filename).expanduser()
    if not path.is_absolute():
        path = Path(urdf_path).expanduser().resolve().parent / path
    return path.resolve() if _usable_mesh(path) else None


def _usable_mesh(path: Path) -> bool:
    """A regular file within the mesh size limit (:func:`~paraservo_viz.inputs.check_input_path`):
    a device, FIFO or huge file counts as missing (the arm is drawn without it)."""
    try:
        check_input_path(path, "mesh")
    except ScenarioError:
        return False
    return True


def filename_handler(urdf_path: str | os.PathLike[str], missing: list[str] | None = None) -> Callable[[str], str]:
    """A yourdfpy ``filename_handler`` built on :func:`mesh_path`: the resolved file, or the name
    unchanged (yourdfpy then skips it) and appended to ``missing`` if given."""

    def handler(fname: str) -> str:
        found = mesh_path(fname, urdf_path)
        if found is None:
            if missing is not None:
                missing.append(fname)
            return fname
        return str(found)

    return handler


def load_with_meshes(path: str | os.PathLike[str], server_files: bool = True) -> tuple[Any | None, tuple[str, ...]]:
    """``(yourdfpy URDF with its visual meshes loaded through mesh_path, ())`` for a viewer, or
    ``(None, names)`` with the visual mesh names that do not resolve (nothing is loaded then;
    ``server_files`` as :func:`mesh_path`). Raises ScenarioError (as :func:`load_robot`) for a file
    that is not a URDF."""
    path = Path(path)
    bare, data = _parse(path, with_bytes=True)
    names = [v.geometry.mesh.filename for link in bare.robot.links for v in link.visuals
             if v.geometry is not None and v.geometry.mesh is not None]  # fmt: skip
    missing = tuple(n for n in names if mesh_path(n, path, server_files) is None)
    if missing:
        return None, missing
    import yourdfpy

    handler = filename_handler(path)
    with quiet_parsers():
        model = yourdfpy.URDF.load(
            io.BytesIO(data),
            filename_handler=handler,
            load_meshes=True,
            build_scene_graph=True,
            mesh_dir=str(path.parent),
        )
    return model, ()


#: Longest URDF path [characters] a message repeats; a longer value (or a name) is described instead.
MAX_SHOWN_PATH = 1024


def resolve_urdf(urdf: str | os.PathLike[str], where: str = "robot.urdf") -> Path:
    """A built-in NAME, ``example-robot-data:NAME`` or a path -> the URDF file. A plain name (no
    folder, no ``.urdf``) is looked up among the built-ins first."""
    text = os.fspath(urdf)
    if not text.strip():
        raise ScenarioError(where, "must name a built-in robot or a URDF file, got an empty string")
    if text.startswith(f"{EXAMPLE_ROBOT_DATA}:"):
        return _example_robot(text, where)
    folder = robots_dir()
    if folder is not None and not looks_like_path(text):
        builtin = folder / f"{text}.urdf"
        try:
            if builtin.is_file():
                return builtin
        except (OSError, ValueError):  # a name too long for a file name, a NUL: no built-in robot
            pass
    path = Path(text).expanduser()
    if os.path.lexists(path):  # a device, FIFO or folder is refused by the reader, naming what it is
        return path
    raise unknown_robot(text, where)


def looks_like_path(urdf: str) -> bool:
    """A ``robot.urdf`` value written as a file path (a folder in it, or the ``.urdf`` suffix), not as a name."""
    return os.sep in urdf or "/" in urdf or urdf.endswith(".urdf")


def unknown_robot(urdf: str, where: str = "robot.urdf") -> ScenarioError:
    """The error for a ``robot.urdf`` that names nothing: a path is shown as typed (escaped, as the
    other files' paths), a name (or a path too long to be one) only described."""
    names = ", ".join(builtin_robots()) or "none found"
    if looks_like_path(urdf) and len(urdf) <= MAX_SHOWN_PATH:
        return ScenarioError(where, f"{printable(urdf)}: no such URDF file (built-in robots: {names})")
    return ScenarioError(where, f"{describe(urdf)}: neither a built-in robot ({names}) nor a URDF file")


@dataclass(frozen=True)
class ChainJoint:
    """One joint on the path base -> end effector. ``origin`` (4x4) places the joint frame in its
    parent link's frame; ``axis`` unit, in the joint frame; ``q_index`` its entry in q (None: fixed);
    limits in rad (m) and rad/s (m/s), None where the URDF has none."""

    name: str
    type: str
    parent: str
    child: str
    origin: FloatArray
    axis: FloatArray
    q_index: int | None
    lower: float | None
    upper: float | None
    velocity: float | None


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A validated URDF: actuated joints in q order with their limits (``lower``/``upper`` [rad or m],
    -inf/+inf where absent; ``max_velocity`` [rad/s or m/s], +inf where absent), the path to the end
    effector and its compiled :class:`~paraservo_viz.robot.kinematics.KinematicChain`."""

    name: str
    path: Path
    base_link: str
    end_effector: str
    links: tuple[str, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    max_velocity: FloatArray
    path_joints: tuple[ChainJoint, ...]
    chain: KinematicChain
    names: Names

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def check_q(self, q: ArrayLike, where: str = "robot.q0") -> FloatArray:
        """A joint vector: n finite numbers within the position limits, as a float array."""
        try:
            a = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise ScenarioError(where, f"must be a list of {self.n_joints} numbers, got {describe(q)}") from None
        if a.ndim != 1 or len(a) != self.n_joints:
            got = f"{len(a)} values" if a.ndim == 1 else f"shape {a.shape}"
            listed = f" ({', '.join(self.joint_names)})" if self.names.trusted else ""
            raise ScenarioError(where, f"has {got}, {self.path.name} has {self.n_joints} actuated joints{listed}")
        for i, (x, lo, hi, name) in enumerate(zip(a.tolist(), self.lower, self.upper, self.joint_names)):
            if not math.isfinite(x):
                raise ScenarioError(f"{where}[{i}]", f"must be a finite number, got {x}")
            if x < lo - LIMIT_TOLERANCE or x > hi + LIMIT_TOLERANCE:
                side, limit = ("lower", lo) if x < lo else ("upper", hi)
                raise ScenarioError(
                    f"{where}[{i}]", f"{x:.6g} is beyond {self.names.joint(name)}'s {side} limit {limit:.6g}"
                )
        return a


def load_robot(urdf: str | os.PathLike[str], end_effector: str | None = None) -> RobotModel:
    """Load and validate a URDF (path or built-in NAME); ``end_effector`` a link name (default: the
    link farthest from the base, if that is unique). Raises ScenarioError (module docstring)."""
    path = resolve_urdf(urdf)
    model = _parse(path)
    joints = list(model.robot.joints)
    links = tuple(link.name for link in model.robot.links)
    label = printable(path.name)
    names = Names(tuple(j.name for j in joints), links, trusted=is_trusted(path))
    base = check_graph(joints, links, names, label)
    check_finite_origins(model.robot, names, label)
    for j in joints:
        if j.type not in JOINT_TYPES:
            kinds = ", ".join(JOINT_TYPES[:-1]) + " and " + JOINT_TYPES[-1]
            raise ScenarioError(
                "robot.urdf", f"{label}: {names.joint(j.name)} is not of a supported type (only {kinds} joints)"
            )
    actuated = list(model.actuated_joints)
    if not actuated:
        raise ScenarioError("robot.urdf", f"{label}: every joint is fixed: nothing can move the camera")
    joint_names = tuple(j.name for j in actuated)
    lower, upper, vmax = _limits(actuated, label, names)
    parent_joint = {j.child: j for j in joints}
    if end_effector is None:
        end_effector = _farthest_leaf(links, parent_joint, base, label, names)
    if end_effector not in links:
        shown = (", ".join(links) if len(links) <= 20 else ", ".join(links[:20]) + ", ...") if names.trusted else ""
        raise ScenarioError(
            "robot.end_effector",
            f"{describe(end_effector)} is not a link of {label}" + (f" (links: {shown})" if shown else ""),
        )
    path_joints = _path(end_effector, parent_joint, joint_names, lower, upper, vmax, label, names)
    check_path(path_joints, base, end_effector, names, label)
    chain = KinematicChain.build(
        [j.origin for j in path_joints] or np.zeros((0, 4, 4)),
        [j.axis for j in path_joints] or np.zeros((0, 3)),
        tuple(j.type for j in path_joints),
        tuple(j.q_index for j in path_joints),
        len(joint_names),
    )
    return RobotModel(
        name=model.robot.name or path.stem,
        path=path,
        base_link=base,
        end_effector=end_effector,
        links=links,
        joint_names=joint_names,
        joint_types=tuple(j.type for j in actuated),
        lower=lower,
        upper=upper,
        max_velocity=vmax,
        path_joints=path_joints,
        chain=chain,
        names=names,
    )


def _parse(path: Path, with_bytes: bool = False) -> Any:
    """yourdfpy's model of the file (kinematics only), or a one-line ScenarioError: the bytes read by
    :func:`~paraservo_viz.inputs.read_input` (a regular file of at most 16 MiB), checked by the
    hardened parse (:func:`~.urdf_checks.parse_xml`) before yourdfpy sees them; its log kept quiet.
    ``with_bytes``: ``(model, the file's bytes)``."""
    label = printable(path.name)
    data = read_input(path, "urdf", f"robot.urdf: {printable(str(path))}")
    root = parse_xml(data, label)  # well-formed, no DTD, <robot>: yourdfpy would "recover" silently
    check_vectors(root, names_of(root, is_trusted(path)), label)
    import yourdfpy  # ~0.4 s of imports (trimesh): only when a robot is loaded

    try:
        with quiet_parsers():
            model = yourdfpy.URDF.load(
                io.BytesIO(data), build_scene_graph=False, load_meshes=False, mesh_dir=str(path.parent)
            )
    except Exception as exc:  # a malformed element (missing attribute, bad number): one line
        raise ScenarioError("robot.urdf", f"{label}: not a valid URDF ({type(exc).__name__})") from None
    return (model, data) if with_bytes else model


@contextmanager
def quiet_parsers() -> Iterator[None]:
    """yourdfpy's (and trimesh's) log records dropped while it parses a file: they quote the file
    and would reach stderr through the root logger's last-resort handler; numpy's warnings of the
    origins it composes (a RuntimeWarning naming trimesh's file) silenced."""
    loggers = [logging.getLogger(name) for name in ("yourdfpy", "trimesh")]
    before = [lg.disabled for lg in loggers]
    for lg in loggers:
        lg.disabled = True
    try:
        with np.errstate(all="ignore"):  # an inf in an origin: checked after (check_finite_origins)
            yield
    finally:
        for lg, was in zip(loggers, before):
            lg.disabled = was


def is_trusted(path: Path) -> bool:
    """True for a file of the built-in robots or of example-robot-data (names may be shown)."""
    resolved = path.resolve()
    return any(
        folder is not None and resolved.is_relative_to(folder.resolve())
        for folder in (robots_dir(), example_robot_data_dir())
    )


def _limits(actuated: list[Any], label: str, names: Names) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(lower, upper, max velocity) per actuated joint, +-inf where absent; refuses NaN, infinite
    or inverted limits and negative velocities."""
    n = len(actuated)
    lower, upper, vmax = np.full(n, -np.inf), np.full(n, np.inf), np.full(n, np.inf)
    for i, j in enumerate(actuated):
        lim = j.limit
        if lim is None:
            continue
        where = f"{label}: {names.joint(j.name)}"
        for attr in ("lower", "upper", "velocity"):
            v = getattr(lim, attr)
            if v is not None and not math.isfinite(v):
                raise ScenarioError("robot.urdf", f"{where}: limit {attr} = {v} must be finite (or absent)")
        if j.type != "continuous":  # URDF: a continuous joint's lower/upper are ignored
            if lim.lower is not None and lim.upper is not None and lim.lower > lim.upper:
                raise ScenarioError("robot.urdf", f"{where}: lower limit {lim.lower} is above upper limit {lim.upper}")
            if lim.lower is not None:
                lower[i] = lim.lower
            if lim.upper is not None:
                upper[i] = lim.upper
        if lim.velocity is not None:
            if lim.velocity < 0:
                raise ScenarioError("robot.urdf", f"{where}: velocity limit {lim.velocity} is negative")
            if lim.velocity > 0:
                vmax[i] = lim.velocity
    return lower, upper, vmax


def _farthest_leaf(links: tuple[str, ...], parent_joint: dict[str, Any], base: str, label: str, names: Names) -> str:
    """The link with the most joints between it and the base, if unique."""

    def depth(link: str) -> int:
        d = 0
        while link in parent_joint and d <= len(links):
            link = parent_joint[link].parent
            d += 1
        return d

    depths = {name: depth(name) for name in links}
    best = max(depths.values())
    deepest = [name for name, d in depths.items() if d == best]
    if len(deepest) != 1:
        shown = ", ".join(names.link(d) for d in deepest[:10])
        raise ScenarioError("robot.end_effector", f"{label}: name the end-effector link (candidates: {shown})")
    return deepest[0]


def _path(
    end_effector: str,
    parent_joint: dict[str, Any],
    joint_names: tuple[str, ...],
    lower: FloatArray,
    upper: FloatArray,
    vmax: FloatArray,
    label: str,
    names: Names,
) -> tuple[ChainJoint, ...]:
    """The joints from the base to ``end_effector``, base first, as :class:`ChainJoint`."""
    out = []
    link = end_effector
    while link in parent_joint:
        j = parent_joint[link]
        if j.mimic is not None:
            raise ScenarioError(
                "robot.urdf",
                f"{label}: {names.joint(j.name)} on the path to the end effector mimics another: not supported",
            )
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)  # finite: checked
        axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
        if not np.all(np.isfinite(axis)):
            raise ScenarioError("robot.urdf", f"{label}: {names.joint(j.name)}: axis is not finite")
        norm = float(np.linalg.norm(axis))
        if j.type != "fixed" and norm < 1e-9:
            raise ScenarioError("robot.urdf", f"{label}: {names.joint(j.name)}: axis is zero")
        if j.type == "prismatic" and abs(norm - 1.0) > 1e-6:  # q would not be metres along it
            raise ScenarioError(
                "robot.urdf",
                f"{label}: {names.joint(j.name)}: a prismatic axis must be a unit vector, |axis| = {norm:.6g}",
            )
        k = joint_names.index(j.name) if j.type != "fixed" else None
        out.append(
            ChainJoint(
                name=j.name,
                type=j.type,
                parent=j.parent,
                child=j.child,
                origin=origin,
                axis=axis / norm if norm > 0 else axis,
                q_index=k,
                lower=None if k is None or not math.isfinite(lower[k]) else float(lower[k]),
                upper=None if k is None or not math.isfinite(upper[k]) else float(upper[k]),
                velocity=None if k is None or not math.isfinite(vmax[k]) else float(vmax[k]),
            )
        )
        link = j.parent
    return tuple(reversed(out))
