"""No external entities, no network, no entity expansion: SSDs, SSVs and FMUs' model descriptions
carrying XXE, "billion laughs" or external-DTD payloads are refused before any entity exists; what
XML can reference without a DOCTYPE (schema locations, XInclude) stays inert."""
import re
import time
import zipfile

import pytest
from fmpy import read_model_description
from lxml import etree

from helpers.commands import cli
from helpers.hostile import LoopbackServer, edit, unpack, zip_with
from orchestrator import SSPError
from orchestrator.binding import check_ssp
from orchestrator.ssp import parse_xml, read_ssd, read_ssv

SECRET = "TOPSECRET-4f1c"
DECLARATION = '<?xml version="1.0" encoding="UTF-8"?>'
LAUGHS = ('<!DOCTYPE r [<!ENTITY l0 "lol">'
          + "".join(f'<!ENTITY l{i} "{f"&l{i - 1};" * 10}">' for i in range(1, 10)) + "]>")
PAYLOADS = {   # name -> (DOCTYPE, text put at the start of the first attribute); {secret}, {port} filled in
    "xxe file": ('<!DOCTYPE r [<!ENTITY e SYSTEM "file://{secret}">]>', "&e;"),
    "xxe network": ('<!DOCTYPE r [<!ENTITY e SYSTEM "http://127.0.0.1:{port}/e">]>', "&e;"),
    "internal entity": ('<!DOCTYPE r [<!ENTITY e "EXPANDED">]>', "&e;"),
    "billion laughs": (LAUGHS, "&l9;"),
    "external DTD": ('<!DOCTYPE r SYSTEM "http://127.0.0.1:{port}/r.dtd">', ""),
    "parameter entity": ('<!DOCTYPE r [<!ENTITY % p SYSTEM "http://127.0.0.1:{port}/p.dtd"> %p;]>', ""),
}


@pytest.fixture
def secret(tmp_path):
    path = tmp_path / "secret.txt"
    path.write_text(SECRET)
    return path


def _poison(path, payload, attribute, secret, port):
    """Put ``payload``'s DOCTYPE after the XML declaration of ``path`` and its reference into the
    first ``attribute``."""
    doctype, reference = (part.format(secret=secret, port=port) for part in PAYLOADS[payload])
    text = path.read_text()
    assert text.startswith(DECLARATION) and f'{attribute}="' in text
    body = text[len(DECLARATION):].replace(f'{attribute}="', f'{attribute}="{reference}', 1)
    path.write_text(DECLARATION + doctype + body)
    return path


def _refused_quietly(call, message, server):
    started = time.perf_counter()
    with pytest.raises(SSPError, match=message) as info:
        call()
    assert time.perf_counter() - started < 1.0      # refused at once, not after expanding anything
    assert server.connections == 0 and SECRET not in str(info.value) and "EXPANDED" not in str(info.value)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_ssd_with_an_entity_payload_is_refused(ssp_folder, secret, payload, no_fmu_stepped):
    with LoopbackServer() as server:
        ssd = _poison(ssp_folder / "SystemStructure.ssd", payload, "name", secret, server.port)
        _refused_quietly(lambda: check_ssp(ssp_folder),
                         rf"^{re.escape(str(ssd))}: a DOCTYPE declaration is not allowed", server)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_ssv_bound_in_the_ssd_with_an_entity_payload_is_refused(ssp_folder, secret, payload, no_fmu_stepped):
    with LoopbackServer() as server:
        ssv = _poison(ssp_folder / "resources" / "paperA_plant_nominal.ssv", payload, "name", secret, server.port)
        _refused_quietly(lambda: check_ssp(ssp_folder),
                         rf"^{re.escape(str(ssv))}: a DOCTYPE declaration is not allowed", server)
        _refused_quietly(lambda: read_ssv(ssv), "a DOCTYPE declaration is not allowed", server)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_model_description_with_an_entity_payload_is_refused(built, ssp_folder, tmp_path, secret, payload,
                                                             no_fmu_stepped):
    fmu = ssp_folder / "resources" / "paperA_NCGPC.fmu"
    with LoopbackServer() as server:
        _poisoned_fmu(built["fmus"]["paperA_NCGPC"], fmu, tmp_path, payload, secret, server.port)
        _refused_quietly(lambda: check_ssp(ssp_folder),
                         rf"^{re.escape(str(fmu))}/modelDescription.xml: a DOCTYPE declaration is not allowed", server)


def _poisoned_fmu(fmu, destination, tmp_path, payload, secret, port):
    """A copy of ``fmu`` at ``destination`` whose modelDescription.xml carries ``payload``."""
    with zipfile.ZipFile(fmu) as zf:
        entries = [(e, zf.read(e)) for e in zf.infolist()]
    description = tmp_path / "modelDescription.xml"
    description.write_bytes(dict((e.filename, data) for e, data in entries)["modelDescription.xml"])
    _poison(description, payload, "description", secret, port)
    return zip_with(destination, [(e, description.read_bytes() if e.filename == "modelDescription.xml" else data)
                                  for e, data in entries])


def test_fmpy_alone_would_expand_an_internal_entity_of_a_model_description(built, tmp_path, secret):
    # why the model description is read by our parser before fmpy's: fmpy substitutes entities
    folder = unpack(_poisoned_fmu(built["fmus"]["paperA_NCGPC"], tmp_path / "x.fmu", tmp_path, "internal entity",
                                  secret, 9), tmp_path / "x")
    assert read_model_description(str(folder), validate=False).description.startswith("EXPANDED")
    with pytest.raises(SSPError, match="a DOCTYPE declaration is not allowed"):
        parse_xml(folder / "modelDescription.xml")


def test_validate_command_refuses_a_poisoned_fmu(built, tmp_path, secret):
    evil = _poisoned_fmu(built["fmus"]["paperA_NCGPC"], tmp_path / "evil.fmu", tmp_path, "xxe file", secret, 9)
    run = cli("validate", evil)
    assert run.returncode == 1 and f"INVALID  {evil}" in run.stdout
    assert f"{evil}/modelDescription.xml: a DOCTYPE declaration is not allowed" in run.stdout
    assert SECRET not in run.stdout + run.stderr


def test_ssv_given_on_the_command_line_with_a_payload_is_refused(ncgpc_ssp, ssp_folder, tmp_path, secret):
    ssv = _poison(ssp_folder / "resources" / "paperA_plant_table4_Lb+10.ssv", "xxe file", "name", secret, 9)
    run = cli("run", ncgpc_ssp, "--ssv", f"plant={ssv}", "--out", tmp_path / "out")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert f"error: {ssv}: a DOCTYPE declaration is not allowed" in run.stderr and SECRET not in run.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("encoding, body, message", [
    ("UTF-7", "+ADw-!DOCTYPE r+AD4-", "declares encoding 'UTF-7'; SSP and FMI documents are UTF-8"),
    ("UTF-16", "", "malformed XML"),
])
def test_documents_not_in_utf8_are_refused(ssp_folder, encoding, body, message, no_fmu_stepped):
    # another encoding could hide a DOCTYPE from the check of the raw bytes
    ssd = ssp_folder / "SystemStructure.ssd"
    text = ssd.read_text().replace(DECLARATION, f'<?xml version="1.0" encoding="{encoding}"?>{body}', 1)
    ssd.write_bytes(text.encode("utf-16") if encoding == "UTF-16" else text.encode())
    with pytest.raises(SSPError, match=rf"^{re.escape(str(ssd))}(:\d+)?: {message}"):
        check_ssp(ssp_folder)


def test_schema_location_and_xinclude_stay_inert(ssp_folder, secret):
    ssd = ssp_folder / "SystemStructure.ssd"
    with LoopbackServer() as server:
        edit(ssd, 'name="paperA_ncgpc_circle"\n',
             'name="paperA_ncgpc_circle"\n    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"\n'
             '    xsi:schemaLocation="http://ssp-standard.org/SSP1/SystemStructureDescription '
             f'http://127.0.0.1:{server.port}/SystemStructureDescription.xsd"\n')
        edit(ssd, "<osp:Algorithm>",
             "<osp:Algorithm>"
             f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="file://{secret}" parse="text"/>'
             f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="http://127.0.0.1:{server.port}/x"/>')
        system = read_ssd(ssp_folder)
        assert check_ssp(ssp_folder) == []
    assert server.connections == 0
    assert system.step_size == 0.001 and len(system.connections) == 14
    assert SECRET not in etree.tostring(parse_xml(ssd, "SystemStructureDescription.xsd")).decode()


def test_export_refuses_an_ssp_whose_model_description_is_poisoned(built, ssp_folder, tmp_path, secret):
    fmu = _poisoned_fmu(built["fmus"]["paperA_NCGPC"], ssp_folder / "resources" / "paperA_NCGPC.fmu", tmp_path,
                        "internal entity", secret, 9)
    run = cli("export", ssp_folder, "--out", tmp_path / "loop.fmu")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert f"error: {fmu}/modelDescription.xml: a DOCTYPE declaration is not allowed" in run.stderr
    assert not (tmp_path / "loop.fmu").exists()
