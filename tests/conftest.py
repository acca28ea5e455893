import os

import pytest

import mitsuba_ir  # noqa: F401  (libLLVM + plugin registration before mitsuba is used)


@pytest.fixture(scope="session")
def mi_spectral():
    """Mitsuba in the llvm_ad_spectral variant with the project's plugins registered."""
    import mitsuba as mi

    mi.set_variant("llvm_ad_spectral")
    return mi


def pytest_report_header(config):
    return f"DRJIT_LIBLLVM_PATH={os.environ.get('DRJIT_LIBLLVM_PATH')}"
