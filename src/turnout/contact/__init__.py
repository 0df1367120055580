"""Wheel–rail contact: profiles, contact geometry and tables, Hertz or Kik–Piotrowski patches,
FASTSIM or Polach creep forces.

Axes everywhere: track x forward, y to the right, z down; profiles in side-local axes (y towards
the field side, z down), the left side mirrored. Modules:

* :mod:`~turnout.contact.profiles` — :class:`Profile`, Simpack .prw/.prr and S1002 readers;
* :mod:`~turnout.contact.sampling` — profiles on a uniform grid with slope and curvature;
* :mod:`~turnout.contact.geometry` — contact candidates of one wheel on one rail (direct);
* :mod:`~turnout.contact.table` — the same tabulated over (Δy, roll), compiled lookup;
* :mod:`~turnout.contact.wheelset` — layout, wheelset ↔ profile pose, rigid rolling geometry;
* :mod:`~turnout.contact.hertz`, :mod:`~turnout.contact.kalker`, :mod:`~turnout.contact.creep`,
  :mod:`~turnout.contact.creepage` — normal and tangential contact;
* :mod:`~turnout.contact.kik_piotrowski` — non-Hertzian (Kik–Piotrowski) normal contact on the
  separation function, several valleys merged into one patch; :mod:`~turnout.contact.kp_step`
  the same inside the compiled step (``[contact] normal = "kik-piotrowski"``);
* :mod:`~turnout.contact.fastsim`, :mod:`~turnout.contact.fastsim_table` — Kalker's FASTSIM;
* :mod:`~turnout.contact.slices`, :mod:`~turnout.contact.sliced_contact` — rails whose section
  varies along the track;
* :mod:`~turnout.contact.wheel_rail` — the compiled per-wheel evaluation and its index constants;
* :mod:`~turnout.contact.model` — :class:`WheelRailContact`, assembled from profiles.
"""

from turnout.contact.geometry import Candidate, contact_candidates
from turnout.contact.model import Material, WheelRailContact, build_contact, manchester_contact
from turnout.contact.profiles import (
    Profile,
    inclined,
    manchester_rail,
    manchester_wheel,
    read_simpack_profile,
    s1002_profile,
)
from turnout.contact.sampling import SampledProfile, sample
from turnout.contact.table import ContactTable, build_table
from turnout.contact.wheelset import Layout, equivalent_conicity, local_pose, rigid_contact

__all__ = [
    "Candidate",
    "ContactTable",
    "Layout",
    "Material",
    "Profile",
    "SampledProfile",
    "WheelRailContact",
    "build_contact",
    "build_table",
    "contact_candidates",
    "equivalent_conicity",
    "inclined",
    "local_pose",
    "manchester_contact",
    "manchester_rail",
    "manchester_wheel",
    "read_simpack_profile",
    "rigid_contact",
    "s1002_profile",
    "sample",
]
