"""Zenoh over TLS: a test CA and a certificate for 127.0.0.1 made here with openssl; `cosim run`
listens on tls/127.0.0.1:PORT with them; a Python zenoh client that trusts the CA receives every
frame, and a client that trusts another CA is refused; with mutual TLS, a client must also
present a certificate of that CA."""
import json
import subprocess
import threading
import time

import pytest
import zenoh

from conftest import RunStatus, FMU_DIR, ROOT, built, free_port


def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def make_ca(d, name):
    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj", f"/CN={name}",
            "-keyout", f"{name}.key", "-out", f"{name}.pem", cwd=d)
    return d / f"{name}.pem"


@pytest.fixture
def pki(tmp_path):
    ca = make_ca(tmp_path, "test-ca")
    (tmp_path / "san.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=127.0.0.1", "-keyout", "run.key",
            "-out", "run.csr", cwd=tmp_path)
    openssl("x509", "-req", "-in", "run.csr", "-CA", "test-ca.pem", "-CAkey", "test-ca.key",
            "-CAcreateserial", "-days", "2", "-extfile", "san.cnf", "-out", "run.pem", cwd=tmp_path)
    # A client's certificate, signed by the same CA (for mutual TLS).
    openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=watcher", "-keyout", "client.key",
            "-out", "client.csr", cwd=tmp_path)
    openssl("x509", "-req", "-in", "client.csr", "-CA", "test-ca.pem", "-CAkey", "test-ca.key",
            "-CAcreateserial", "-days", "2", "-extfile", "san.cnf", "-out", "client.pem", cwd=tmp_path)
    other = make_ca(tmp_path, "other-ca")
    return {"ca": ca, "cert": tmp_path / "run.pem", "key": tmp_path / "run.key", "other": other,
            "client_cert": tmp_path / "client.pem", "client_key": tmp_path / "client.key"}


def client(endpoint, ca, cert=None, key=None):
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(ca)))
    if cert:
        conf.insert_json5("transport/link/tls/enable_mtls", "true")
        conf.insert_json5("transport/link/tls/connect_certificate", json.dumps(str(cert)))
        conf.insert_json5("transport/link/tls/connect_private_key", json.dumps(str(key)))
    return conf


def open_when_listening(conf):
    deadline = time.time() + 30
    while time.time() < deadline:
        try:
            return zenoh.open(conf)
        except Exception:  # the run is not listening yet
            time.sleep(0.2)
    raise AssertionError("could not connect over TLS")


def test_mutual_tls_admits_a_certified_client_only(cosim_bin, tmp_path, pki):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    run = subprocess.Popen(
        [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--set", "name=mtls_run",
         "--listen", endpoint, "--tls-cert", str(pki["cert"]), "--tls-key", str(pki["key"]),
         "--tls-ca", str(pki["ca"]), "--tls-mutual", "--wait-for-subscriber", "30", "--realtime", "20",
         "--stop-time", "2", "--quiet", "--out", str(tmp_path / "run")],
        stderr=subprocess.PIPE, text=True)
    frames = []
    with open_when_listening(client(endpoint, pki["ca"], pki["client_cert"], pki["client_key"])) as s:
        sub = s.declare_subscriber(
            "cosim/mtls_run/frame",
            lambda x: frames.append(int.from_bytes(bytes(x.payload.to_bytes())[:8], "little")))
        status = RunStatus(s, "mtls_run")
        # Trusting the CA is not enough: without a certificate of its own a client is refused.
        with pytest.raises(Exception):
            zenoh.open(client(endpoint, pki["ca"]))
        _, err = run.communicate(timeout=120)
        status.wait(lambda: len(frames))
        sub.undeclare()
        status.undeclare()
    assert run.returncode == 0, err
    status.assert_accounted(frames, 201)


def test_frames_arrive_over_tls_and_a_client_without_the_ca_is_refused(cosim_bin, tmp_path, pki):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    run = subprocess.Popen(
        [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--set", "name=tls_run",
         "--listen", endpoint, "--tls-cert", str(pki["cert"]), "--tls-key", str(pki["key"]),
         "--tls-ca", str(pki["ca"]), "--wait-for-subscriber", "30", "--realtime", "10", "--quiet",
         "--out", str(tmp_path / "run")],
        stderr=subprocess.PIPE, text=True)
    frames, lock = [], threading.Lock()

    def on_frame(sample):
        with lock:
            frames.append(int.from_bytes(bytes(sample.payload.to_bytes())[:8], "little"))

    session = None
    deadline = time.time() + 30
    while session is None and time.time() < deadline:
        try:
            session = zenoh.open(client(endpoint, pki["ca"]))
        except Exception:  # the run is not listening yet
            time.sleep(0.2)
    assert session is not None, "could not connect over TLS"
    with session:
        sub = session.declare_subscriber("cosim/tls_run/frame", on_frame)
        status = RunStatus(session, "tls_run")
        # A client that trusts another CA does not get through the handshake.
        with pytest.raises(Exception):
            zenoh.open(client(endpoint, pki["other"]))
        _, err = run.communicate(timeout=120)
        status.wait(lambda: len(frames))
        sub.undeclare()
        status.undeclare()
    assert run.returncode == 0, err
    assert "not on loopback" not in err
    status.assert_accounted(frames, 1001)
