"""Rates that the control loop would round are reported, not silently changed."""

from fctl.dsl import compile_text


def test_a_rate_that_does_not_divide_the_control_rate_is_a_warning():
    c = compile_text("neighbour rate=15Hz\nrates log=5Hz\nserial\n")
    rate = [w for w in c.warnings if w.code == "rate"]
    assert len(rate) == 1
    assert "neighbour rate=15 Hz" in rate[0].message and "at 20 Hz" in rate[0].message
    assert rate[0].span.line == 1


def test_rates_that_divide_draw_no_warning():
    c = compile_text("neighbour rate=10Hz\nobstacle rate=5Hz\nrates control=50Hz log=25Hz check=10Hz\nserial\n")
    assert not [w for w in c.warnings if w.code == "rate"]
