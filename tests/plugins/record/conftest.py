from tests.core.conftest import manager, rig_config, run_cli, testrig_path  # noqa: F401
