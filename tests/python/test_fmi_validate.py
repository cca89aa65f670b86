"""The built FMU passes fmpy's validation and declares what is implemented."""

import zipfile

from fmpy.validation import validate_fmu


def test_fmpy_validate_reports_no_problems(fmu_path):
    assert validate_fmu(str(fmu_path)) == []


def test_archive_layout(fmu_path, md):
    with zipfile.ZipFile(fmu_path) as z:
        names = z.namelist()
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{md.coSimulation.modelIdentifier}.so" in names
        assert "documentation/index.html" in names
        assert all("\\" not in n for n in names)
        assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in z.infolist())


def test_capability_flags(md):
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    assert not cs.providesDirectionalDerivative
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    names = {c for c in md.logCategories}
    assert {"logStatusError", "logCalls"} <= {getattr(c, "name", c) for c in names}
