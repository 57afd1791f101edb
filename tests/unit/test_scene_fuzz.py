"""Property-based scene validation: any mutation of a valid scene either validates or raises
one SceneError that names a field (never another exception)."""

import copy
import math

import tomllib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fem_mooring.errors import SceneError
from fem_mooring.scene import parse
from tests.helpers import CASES, scene_paths

BASES = [
    tomllib.loads((CASES / n).read_text())
    for n in (
        "line2_cyclic.toml",
        "leg_D0_cyclic.toml",
        "leg_D0_decay.toml",
        "plucked_string.toml",
        "axial_ramp.toml",
        "leg_D0_waves.toml",
    )
]
_JONSWAP = copy.deepcopy(BASES[-1])
_JONSWAP["environment"]["waves"] = {"type": "jonswap", "hs": 2.0, "tp": 8.0, "gamma": 3.3}
BASES.append(_JONSWAP)

values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


@st.composite
def mutated(draw):
    base = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        paths = scene_paths(base)
        path = draw(st.sampled_from(paths))
        node = base
        for k in path[:-1]:
            node = node[k]
        op = draw(st.sampled_from(["replace", "delete", "add", "scale"]))
        key = path[-1]
        if op == "replace":
            node[key] = draw(values)
        elif op == "delete":
            del node[key]
        elif op == "add" and isinstance(node, dict):
            node[draw(st.text(min_size=1, max_size=6))] = draw(values)
        elif (
            op == "scale" and isinstance(node[key], int | float) and not isinstance(node[key], bool)
        ):
            node[key] = node[key] * draw(st.sampled_from([-1, 0, 1e-3, 1e3, math.inf, 1e300]))
    return base


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scene_validates_or_names_a_field(data):
    try:
        parse(data)
    except SceneError as exc:
        assert exc.field and str(exc).startswith(exc.field)
        assert "\n" not in str(exc)
