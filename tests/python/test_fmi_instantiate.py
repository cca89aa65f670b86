"""fmi2Instantiate: wrong GUID, wrong fmuType, NULL logger, NULL callbacks."""

import pathlib
from ctypes import byref

from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CoSimulation, fmi2ModelExchange

from conftest import make_callbacks


def raw_slave(md, unzipdir, name):
    return FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )


def instantiate(s, kind, guid, callbacks):
    uri = pathlib.Path(s.unzipDirectory, "resources").as_uri().encode()
    return s.fmi2Instantiate(s.instanceName.encode(), kind, guid.encode(), uri, callbacks, 0, 0)


def test_wrong_guid_returns_null_and_logs(md, unzipdir, log):
    s = raw_slave(md, unzipdir, "wrongguid")
    cb = make_callbacks(log)
    assert not instantiate(s, fmi2CoSimulation, "{not-the-guid}", byref(cb))
    text = log.text("wrongguid")
    assert "GUID" in text and "{not-the-guid}" in text and md.guid in text


def test_model_exchange_is_refused(md, unzipdir, log):
    s = raw_slave(md, unzipdir, "me")
    cb = make_callbacks(log)
    assert not instantiate(s, fmi2ModelExchange, md.guid, byref(cb))
    assert "fmuType" in log.text("me")


def test_null_logger_and_null_callbacks_return_null(md, unzipdir):
    s = raw_slave(md, unzipdir, "nolog")
    cb = fmi2CallbackFunctions()  # every pointer NULL
    assert not instantiate(s, fmi2CoSimulation, md.guid, byref(cb))
    assert not instantiate(s, fmi2CoSimulation, md.guid, None)


def test_right_guid_instantiates_and_survives_the_rejections(md, unzipdir, log):
    s = raw_slave(md, unzipdir, "ok")
    cb = make_callbacks(log)
    c = instantiate(s, fmi2CoSimulation, md.guid, byref(cb))
    assert c
    s.component = c
    assert s.getVersion() == "2.0"
    assert s.getTypesPlatform() == "default"
    s.freeInstance()
