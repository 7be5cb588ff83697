"""cuesim_bridge.config: the UDP ports the launchers give the emulator and the bridge."""


def test_free_udp_ports_lie_below_the_kernels_ephemeral_range_and_skip_a_taken_one(monkeypatch):
    import socket

    from cuesim_bridge import config  # the launchers' port chooser

    ports = config.free_udp_ports(3)
    assert len(set(ports)) == 3 and all(config.PORT_SEARCH_LOW <= p < config._ephemeral_low() for p in ports)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", ports[0]))
        monkeypatch.setattr(config.random.SystemRandom, "sample", lambda self, population, k: [ports[0], *ports[1:]])
        assert config.free_udp_ports(2) == ports[1:]  # the bound one skipped
    # no room below the ephemeral range: ports the kernel numbers (bound to port 0)
    monkeypatch.setattr(config, "_ephemeral_low", lambda: config.PORT_SEARCH_LOW + 5)
    fallback = config.free_udp_ports(2)
    assert len(set(fallback)) == 2 and all(p > 0 for p in fallback)
