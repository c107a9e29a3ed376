"""TLS (server-authenticated and mutual) and bearer tokens, against smoothd's own flags."""

import os

import grpc
import numpy as np
import pytest

import harness
import smoothd
from clips import RATE, noisy_clip

TOKEN = "s3cret-python-client-token"


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    return harness.make_certificates(str(tmp_path_factory.mktemp("tls")))


@pytest.fixture(scope="module")
def secured(servers, certs, tmp_path_factory):
    """A smoothd serving mutual TLS and requiring a token."""
    tokens = os.path.join(str(tmp_path_factory.mktemp("tokens")), "tokens")
    with open(tokens, "w") as f:
        f.write(TOKEN + "\n")
    return servers("--tls_cert=" + certs["server.crt"], "--tls_key=" + certs["server.key"],
                   "--tls_client_ca=" + certs["ca.crt"], "--auth_token_file=" + tokens)


def _client(secured, certs, **kwargs):
    return smoothd.Client(secured.address, tls_ca=certs["ca.crt"],
                          tls_cert=certs["client.crt"], tls_key=certs["client.key"],
                          timeout=20, retries=0, **kwargs)


def test_tls_and_token_smooth_and_stream(secured, certs):
    y = noisy_clip(100, 2)
    with _client(secured, certs, token=TOKEN) as client:
        result = client.smooth(y, RATE, smoothd.BSpline(control_points=10))
        assert result.samples.shape == y.shape
        with client.stream(2, RATE, smoothd.Kalman()) as stream:
            assert stream.push(y[0]).shape == (2,)


def test_pem_bytes_work_as_well_as_paths(secured, certs):
    def read(name):
        with open(certs[name], "rb") as f:
            return f.read()

    with smoothd.Client(secured.address, tls_ca=read("ca.crt"), tls_cert=read("client.crt"),
                        tls_key=read("client.key"), token=TOKEN, timeout=20) as client:
        assert client.capabilities().version


def test_without_the_token_calls_are_unauthenticated_and_health_stays_open(secured, certs):
    with _client(secured, certs) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.smooth(np.zeros((10, 1)), RATE, smoothd.NoFilter())
        assert raised.value.code == grpc.StatusCode.UNAUTHENTICATED
        assert client.health() == "SERVING"  # smoothd --help: health stays open.
    with _client(secured, certs, token="wrong") as client:
        with pytest.raises(smoothd.Error) as raised:
            client.capabilities()
        assert raised.value.code == grpc.StatusCode.UNAUTHENTICATED


def test_a_plaintext_client_does_not_reach_a_tls_server(secured):
    with smoothd.Client(secured.address, token=TOKEN, timeout=5, retries=0) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.health()
    assert raised.value.code == grpc.StatusCode.UNAVAILABLE


def test_a_client_certificate_is_needed_for_mutual_tls(secured, certs):
    with smoothd.Client(secured.address, tls_ca=certs["ca.crt"], token=TOKEN, timeout=5,
                        retries=0) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.health()
    assert raised.value.code == grpc.StatusCode.UNAVAILABLE


def test_health_reports_serving_for_the_server_and_the_service(client):
    assert client.health() == "SERVING"
    assert client.health("smoothd.v1.Smoothd") == "SERVING"
