from tests.core.conftest import testrig_path  # noqa: F401
