"""Mission geometry (chapter 2)."""

import pytest

from buoyland.mission import search_altitude


def test_search_altitude_example_section_2_3():
    """Eq. 2-1/2-2 worked example: min FOV 60 deg, R_p = 10 m, P_e = 2 m give 17.3 m and 1.73 m."""
    h, dh = search_altitude(10.0, 2.0, 60.0)
    assert h == pytest.approx(17.32, abs=0.005)
    assert dh == pytest.approx(1.732, abs=0.0005)
    with pytest.raises(ValueError):
        search_altitude(10.0, 2.0, 180.0)
