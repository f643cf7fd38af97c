"""hdgis.catalog: a bad catalog is refused naming the file, the entry and what was expected."""

from __future__ import annotations

from importlib import resources

import pytest

from hdgis.catalog import SURFACE, load_catalog, parse_catalog
from hdgis.errors import InputError
from hdgis.layers import MESH_LAYERS

SHIPPED = resources.files("hdgis.data").joinpath("classes.toml").read_text(encoding="utf-8")


def test_shipped_catalog_rules_name_only_mesh_layers() -> None:
    catalog = load_catalog()
    assert catalog.rules and {rule.layer for rule in catalog.rules} <= set(MESH_LAYERS)


def test_rule_on_an_unknown_layer_is_refused_with_the_choices() -> None:
    text = SHIPPED.replace('layer = "Lane"', 'layer = "Lanes"', 1)
    assert text != SHIPPED
    with pytest.raises(InputError) as info:
        parse_catalog(text, "my.toml")
    message = str(info.value)
    assert message.startswith("my.toml: [[rule]] #") and "'Lanes'" in message
    assert all(name in message for name in MESH_LAYERS)


def test_rule_on_an_undefined_class_is_refused() -> None:
    text = SHIPPED.replace('class = "driving"', 'class = "no_such_class"', 1)
    assert text != SHIPPED
    with pytest.raises(InputError, match=r"my\.toml: \[\[rule\]\] #\d+: class 'no_such_class' is not defined"):
        parse_catalog(text, "my.toml")


def test_class_of_asprs_inverts_asprs_for_the_first_class_of_each_code() -> None:
    import numpy as np

    from hdgis.catalog import UNKNOWN

    catalog = load_catalog()
    first = {}
    for cls in catalog.classes:
        first.setdefault(cls.asprs, cls.id)
    codes = np.array(sorted(first))
    np.testing.assert_array_equal(catalog.class_of_asprs(codes), [first[c] for c in codes])
    # the round trip holds for every class that is the first with its code
    ids = np.array(sorted(first.values()))
    np.testing.assert_array_equal(catalog.class_of_asprs(catalog.asprs(ids)), ids)
    unused = next(c for c in range(256) if c not in first)
    assert catalog.class_of_asprs(np.array([unused])).tolist() == [UNKNOWN]
    # ids the catalog lacks: ASPRS 1 (unassigned) and grey, in shape and order
    top = max(c.id for c in catalog.classes)
    mixed = np.array([[ids[0], top + 1], [-99, ids[-1]]])
    assert catalog.asprs(mixed).tolist() == [[catalog.asprs(ids[:1])[0], 1], [1, catalog.asprs(ids[-1:])[0]]]
    colours = catalog.rgb(mixed)
    assert colours.shape == (2, 2, 3) and colours.dtype == np.uint8
    assert colours[0, 1].tolist() == [158, 158, 158] and colours[1, 0].tolist() == [158, 158, 158]
    assert colours[1, 1].tolist() == list(catalog.by_id[int(ids[-1])].rgb)
    # codes outside a LAS byte are clamped to it, as before the lookup moved into the catalog
    assert catalog.class_of_asprs(np.array([999, -5])).tolist() == catalog.class_of_asprs(
        np.array([255, 0])).tolist()


def test_surface_treatments_map_to_the_surface_below() -> None:
    catalog = load_catalog()
    ids = catalog.classify("RoadObject", ["-1", "patch", "roadSurface", "-1", "obstacle"],
                           ["OilPath01", "", "", "Stencil_ArrowType4L", "OilPath01"])
    assert ids.tolist() == [SURFACE, SURFACE, SURFACE, 0, 2]  # a typed obstacle stays one


@pytest.mark.parametrize("rule, message", [
    ('layer = "RoadObject"\nsurface = true\nclass = "obstacle"', "a surface rule takes no class"),
    ('layer = "Lane"\ntype = "sidewalk"\nsurface = true', "surface = true applies to RoadObject"),
])
def test_a_bad_surface_rule_is_refused(rule: str, message: str) -> None:
    with pytest.raises(InputError, match=rf"my\.toml: \[\[rule\]\] #1: {message}"):
        parse_catalog(SHIPPED.replace("\n[[rule]]\n", f"\n[[rule]]\n{rule}\n\n[[rule]]\n", 1), "my.toml")


def test_shipped_codes_are_asprs_standard_where_one_fits_and_user_codes_otherwise() -> None:
    """LAS 1.4 R15 table 17: a class with a standard meaning gets that code, the rest 64+."""
    catalog = load_catalog()
    codes = {c.name: c.asprs for c in catalog.classes}
    assert {name: codes[name] for name in ("unknown", "shoulder", "vegetation", "tree", "building",
                                           "driving", "gantry")} == {
        "unknown": 1, "shoulder": 2, "vegetation": 4, "tree": 5, "building": 6, "driving": 11,
        "gantry": 19}
    standard = {1, 2, 4, 5, 6, 11, 19}
    assert all(code >= 64 for name, code in codes.items() if code not in standard), codes
    assert len(set(codes.values())) == len(codes)  # Classification alone names the class
    table = catalog.lookup_table()
    assert table[2] == "shoulder" and table[19] == "gantry"
