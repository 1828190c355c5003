"""The certified optimiser's facade (:mod:`vsmlab.analysis.certified`): what the rest of vsmlab imports."""

from __future__ import annotations

import vsmlab
import vsmlab.analysis as analysis
from vsmlab.analysis import certified

#: The optimiser's names that ``vsmlab.analysis`` exported before the package existed (issue 22): they stay.
ANALYSIS_NAMES = ("StiffnessExtreme", "StiffnessRange", "stiffness_range", "exact_path_applies", "METHODS",
                  "POINT_CLASSES", "point_classes", "DIRECTIONAL_QUANTITIES", "DirectionalExtreme",
                  "DirectionalRange", "PrincipalStiffness", "principal_stiffness", "directional_stiffness",
                  "directional_range", "unit_direction", "check_direction", "StiffnessEnvelope", "stiffness_envelope",
                  "support_curve", "SpringSpace", "spring_space")


def test_every_name_of_the_facade_is_defined_once_and_public():
    assert len(set(certified.__all__)) == len(certified.__all__)
    for name in certified.__all__:
        assert not name.startswith("_")
        assert getattr(certified, name) is not None


def test_vsmlab_analysis_still_exports_the_optimiser_names_as_the_same_objects():
    for name in ANALYSIS_NAMES:
        assert name in analysis.__all__
        assert getattr(analysis, name) is getattr(certified, name)
    assert vsmlab.stiffness_range is certified.stiffness_range


def test_the_facade_names_its_former_private_helpers():
    """bench/ and analysis._control used private names across files; they are public names of the facade now."""
    for name in ("torque_capacities", "evaluate_preloads", "extreme_at", "eig_parts", "kernels_cached",
                 "load_kernels", "estimate_seconds"):
        assert callable(getattr(certified, name))
    mean, radius = certified.eig_parts(3.0, 0.0, 1.0)
    assert (mean, radius) == (2.0, 1.0)  # eigenvalues 3 and 1 of diag(3, 1)
