"""Shared pytest options."""


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden files in tests/golden/ instead of comparing with them "
                          "(or set KERNELSYM_UPDATE_GOLDEN=1)")
