"""Fixtures of the tracker's tests."""

import pytest


@pytest.fixture
def xml_prototype(monkeypatch):
    """The humanoid XML's body as the default prototype (the tests' scenes and their margins were
    made with it; with the prototype shaped like people see each test's note)."""
    from rangetrack.body import model

    monkeypatch.setattr(model, "_DEFAULT", model.build_body_model(geometry=model.BodyGeometry.xml()))
