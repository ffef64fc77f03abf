"""Checks of a URDF file before any kinematics: a hardened XML parse and the joint graph.

* :func:`parse_xml`: the bytes parsed by lxml with no entity expansion, no DTD loaded, no network
  (``resolve_entities=False, load_dtd=False, no_network=True``); a document with a DOCTYPE (which a
  URDF never needs: entities, external DTDs, the "billion laughs") is refused, as is one whose
  root is not ``<robot>``. The parser's messages are not shown (they quote the file).
* :func:`check_graph`: the links and joints form one tree: every joint names defined links, no link
  has two parent joints, exactly one root, every link reached from the root (so no cycle).
* :func:`check_path`: the chain base -> end effector has at least one actuated joint, and the end
  effector is not the base.
* :func:`check_vectors`: every ``<origin>``'s ``xyz`` / ``rpy`` and every ``<axis>``'s ``xyz`` is
  three numbers (yourdfpy would fail on it with an IndexError or a ValueError, said as such).
* :func:`check_finite_origins`: every ``<origin>`` (joints, links' visuals, collisions and
  inertials) is finite: the 3D view draws every link, not only the chain's.

Names that come from the file are shown only for the built-in robots (:class:`Names`); a user's
file is described by element numbers (``<joint> 3``: the third ``<joint>`` of the file), so that no
message quotes the content of a file given by path (a server file must not leak through an error).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ScenarioError

#: Key path of every URDF error.
WHERE = "robot.urdf"


@dataclass(frozen=True)
class Names:
    """How messages name a URDF's joints and links: by name for ``trusted`` files (the built-in
    robots), else by their number in the file (``<joint> 3``, ``<link> 1``, counted from 1)."""

    joints: tuple[str, ...]
    links: tuple[str, ...]
    trusted: bool = False

    def joint(self, name: str) -> str:
        if self.trusted:
            return name
        return f"<joint> {self.joints.index(name) + 1}" if name in self.joints else "a <joint>"

    def link(self, name: str) -> str:
        if self.trusted:
            return name
        return f"<link> {self.links.index(name) + 1}" if name in self.links else "an undefined <link>"


def parse_xml(data: bytes, label: str) -> Any:
    """The root element of a URDF's bytes (lxml), hardened (module docstring), or ScenarioError."""
    from lxml import etree

    parser = etree.XMLParser(
        resolve_entities=False, load_dtd=False, no_network=True, dtd_validation=False, huge_tree=False
    )
    try:
        tree = etree.ElementTree(etree.fromstring(data, parser=parser))
    except etree.XMLSyntaxError as exc:
        if b"<!DOCTYPE" in data:  # e.g. an entity in an attribute, unexpanded: say why
            raise ScenarioError(WHERE, f"{label}: has a DOCTYPE (DTD or entities): not allowed in a URDF") from None
        line = getattr(exc, "lineno", None)
        raise ScenarioError(WHERE, f"{label}: not valid XML{f' (line {line})' if line else ''}") from None
    except ValueError:  # e.g. an encoding declaration lxml refuses
        raise ScenarioError(WHERE, f"{label}: not valid XML") from None
    if tree.docinfo.doctype or tree.docinfo.internalDTD is not None:
        raise ScenarioError(WHERE, f"{label}: has a DOCTYPE (DTD or entities): not allowed in a URDF")
    root = tree.getroot()
    if root.tag != "robot":
        raise ScenarioError(WHERE, f"{label}: not a URDF (the root element is not <robot>)")
    return root


def check_graph(joints: Sequence[Any], links: Sequence[str], names: Names, label: str) -> str:
    """One tree (module docstring); returns the root (base) link."""
    if not links:
        raise ScenarioError(WHERE, f"{label}: has no <link>")
    for kind, all_names in (("joint", [j.name for j in joints]), ("link", list(links))):
        first: dict[str, int] = {}
        for i, name in enumerate(all_names):
            if name in first:  # yourdfpy keeps one of them: the kinematics would silently change
                raise ScenarioError(
                    WHERE,
                    f"{label}: <{kind}> {i + 1} has the name of <{kind}> {first[name] + 1}"
                    f" ({kind} names must be unique)",
                )
            first[name] = i
    known = set(links)
    children: dict[str, list[str]] = {}
    parent_of: dict[str, Any] = {}
    for j in joints:
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in known:
                raise ScenarioError(WHERE, f"{label}: {names.joint(j.name)}: its {role} link is not defined")
        if j.child in parent_of:
            raise ScenarioError(WHERE, f"{label}: {names.link(j.child)} has two parent joints: not a tree")
        parent_of[j.child] = j
        children.setdefault(j.parent, []).append(j.child)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        which = ", ".join(names.link(r) for r in roots[:5]) if roots else "none (a cycle)"
        raise ScenarioError(WHERE, f"{label}: needs exactly one root link, found {which}")
    seen = {roots[0]}
    queue = deque(roots)
    while queue:
        for child in children.get(queue.popleft(), ()):
            if child not in seen:
                seen.add(child)
                queue.append(child)
    if len(seen) != len(known):
        lost = next(name for name in links if name not in seen)
        raise ScenarioError(
            WHERE,
            f"{label}: {len(known) - len(seen)} link(s) not reached from the root, {names.link(lost)} first: "
            "the joints form a cycle",
        )
    return roots[0]


def check_path(path_joints: Sequence[Any], base: str, end_effector: str, names: Names, label: str) -> None:
    """At least one actuated joint between ``base`` and ``end_effector`` (``path_joints``, yourdfpy joints)."""
    if end_effector == base:
        raise ScenarioError(
            "robot.end_effector", f"{label}: the end effector is the base link: nothing moves the camera"
        )
    if all(j.type == "fixed" for j in path_joints):
        raise ScenarioError(
            "robot.end_effector",
            f"{label}: every joint between the base and the end effector is fixed: nothing moves the camera",
        )


def check_finite_origins(robot: Any, names: Names, label: str) -> None:
    """Every origin of yourdfpy's ``robot`` (its joints', and its links' visual, collision and
    inertial ones; 4x4, metres and radians as composed by yourdfpy) is finite, else the one-line
    ScenarioError naming the first element that is not (a NaN or an infinite xyz / rpy)."""
    for j in robot.joints:
        if j.origin is not None and not np.all(np.isfinite(j.origin)):
            raise ScenarioError(WHERE, f"{label}: {names.joint(j.name)}: origin is not finite")
    for link in robot.links:
        parts = [("a visual", v) for v in link.visuals] + [("a collision", c) for c in link.collisions]
        if link.inertial is not None:
            parts.append(("an inertial", link.inertial))
        for kind, part in parts:
            if part.origin is not None and not np.all(np.isfinite(part.origin)):
                raise ScenarioError(WHERE, f"{label}: {names.link(link.name)}: {kind} origin is not finite")


#: the vector attributes of a URDF: (element, attribute) -> how many numbers
_VECTORS = {("origin", "xyz"): 3, ("origin", "rpy"): 3, ("axis", "xyz"): 3}


def names_of(root: Any, trusted: bool) -> Names:
    """The :class:`Names` of a parsed URDF (:func:`parse_xml`'s root): its top-level joints and links."""
    joints = tuple(str(j.get("name", "")) for j in root.findall("joint"))
    links = tuple(str(link.get("name", "")) for link in root.findall("link"))
    return Names(joints, links, trusted=trusted)


def check_vectors(root: Any, names: Names, label: str) -> None:
    """Every vector attribute (``_VECTORS``) of the joints and of the links' visuals, collisions and
    inertials is three numbers, else a one-line ScenarioError naming the element and how many
    numbers it has (never the text: it may not be the user's)."""
    owners: list[tuple[str, Any]] = [(names.joint(str(j.get("name", ""))), j) for j in root.findall("joint")]
    for link in root.findall("link"):
        where = names.link(str(link.get("name", "")))
        for kind, said in (("visual", "a visual"), ("collision", "a collision"), ("inertial", "an inertial")):
            owners += [(f"{where}: {said}", part) for part in link.findall(kind)]
    for who, owner in owners:
        for (tag, attr), n in _VECTORS.items():
            for el in owner.findall(tag):
                text = el.get(attr)
                if text is None:
                    continue
                words = text.split()
                try:
                    [float(w) for w in words]
                except ValueError:
                    raise ScenarioError(WHERE, f"{label}: {who}: {tag} {attr} is not {n} numbers") from None
                if len(words) != n:
                    raise ScenarioError(
                        WHERE, f"{label}: {who}: {tag} {attr} has {len(words)} number{'s' * (len(words) != 1)}, not {n}"
                    )
