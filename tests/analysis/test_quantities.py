"""Tests of vsmlab.analysis._quantities and the registry of quantities (vsmlab._constants.QUANTITY_REGISTRY):
every map quantity declared once, the older names views of it, each binding what map_quantity computes."""

import numpy as np
import pytest

import vsmlab
from vsmlab._constants import QUANTITY_REGISTRY as REGISTRY
from vsmlab._constants import (CONTROL_MAP_QUANTITIES, DIRECTION_QUANTITIES, MAP_QUANTITIES,
                              PLATFORM_MAP_QUANTITIES)
from vsmlab.analysis import (QUANTITY_BINDINGS, QUANTITY_LABELS, QUANTITY_REGISTRY, check_quantity,
                             directional_range, map_quantity, stiffness_range)
from vsmlab.explore._state import QUANTITY_TEXT, quantities
from vsmlab.model import design


def test_the_registry_is_the_one_definition_of_the_names():
    assert QUANTITY_REGISTRY is REGISTRY  # the analysis facade re-exports the one definition
    assert tuple(QUANTITY_REGISTRY) == MAP_QUANTITIES + CONTROL_MAP_QUANTITIES + PLATFORM_MAP_QUANTITIES
    assert MAP_QUANTITIES == ("lndet-min", "lndet-max", "sv", "condition")
    assert CONTROL_MAP_QUANTITIES == ("kdir-range", "lambda-min-range", "lambda-max-range", "anisotropy-range")
    assert PLATFORM_MAP_QUANTITIES == ("orientation-range",)
    assert DIRECTION_QUANTITIES == ("kdir-range",)
    assert all(name == q.name for name, q in QUANTITY_REGISTRY.items())
    # every map quantity applies to a platform too (its control ranges since issue 23, SPEC section 12)
    assert not any(q.two_dof for q in QUANTITY_REGISTRY.values())


def test_labels_and_menu_texts_are_views_of_the_registry():
    assert list(QUANTITY_LABELS) == list(QUANTITY_BINDINGS) == list(MAP_QUANTITIES + CONTROL_MAP_QUANTITIES)
    assert all(QUANTITY_LABELS[q] == QUANTITY_REGISTRY[q].label for q in QUANTITY_LABELS)
    assert QUANTITY_TEXT == {q: QUANTITY_REGISTRY[q].text for q in quantities()}
    assert all("$" not in q.text for q in QUANTITY_REGISTRY.values())  # the explorer's page has no LaTeX


def test_the_cli_offers_every_quantity_of_the_registry(capsys):
    parser = vsmlab.cli.build_parser()
    assert [parser.parse_args(["map", "3R^RR", "--quantity", q]).quantity for q in QUANTITY_REGISTRY] == \
        list(QUANTITY_REGISTRY)
    with pytest.raises(SystemExit):
        parser.parse_args(["map", "3R^RR", "--quantity", "kdir"])
    assert "invalid choice" in capsys.readouterr().err


def test_map_quantity_accepts_exactly_the_bound_quantities():
    assert [check_quantity(q.upper()) for q in QUANTITY_BINDINGS] == list(QUANTITY_BINDINGS)
    with pytest.raises(vsmlab.errors.OptionError, match="unknown quantity"):
        check_quantity("orientation-range")  # computed by orientation_map on its own grid, not map_quantity


@pytest.mark.parametrize("name", list(QUANTITY_BINDINGS))
def test_each_binding_is_its_function_and_field(name):
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    direction = 30.0 if QUANTITY_REGISTRY[name].direction else None
    ws, values, label, rng = map_quantity(mech, (1, 1, 1), name, 9, direction=direction)
    assert label == QUANTITY_REGISTRY[name].label and values.shape == (ws.n_points,)
    if QUANTITY_BINDINGS[name].argument is None:
        ref = stiffness_range(ws.config)
        expected = {"lndet-min": ref.minimum.lndet, "lndet-max": ref.maximum.lndet, "sv": ref.sv,
                    "condition": ws.config.condition}[name]
    else:
        ref = directional_range(ws.config, name[: -len("-range")], direction=direction)
        expected = ref.maximum.value - ref.minimum.value
    np.testing.assert_array_equal(values, expected)


def test_only_the_quantities_that_need_a_direction_take_one():
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    with pytest.raises(vsmlab.errors.OptionError, match="kdir-range needs a direction"):
        map_quantity(mech, (1, 1, 1), "kdir-range", 9)
    with pytest.raises(vsmlab.errors.OptionError, match="applies to kdir-range only, not to sv"):
        map_quantity(mech, (1, 1, 1), "sv", 9, direction=10.0)


def test_a_control_quantity_maps_a_platform():
    """A platform's control range is that of its scaled 3x3 K' (SPEC section 12): the map is its span."""
    mech = design("4R^RR", platform=0.1)
    ws, values, _, rng = map_quantity(mech, (1, 1, 1, 1), "lambda-min-range", 9, load=(0.0, -2.0))
    assert ws.n_points > 0 and np.all(rng.certified)
    np.testing.assert_array_equal(values, rng.maximum.value - rng.minimum.value)
    assert rng.maximum.K.shape == (ws.n_points, 3, 3)
