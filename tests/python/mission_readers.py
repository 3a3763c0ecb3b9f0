"""The exported missions read back by the parsers a flight stack's users have: MAVSDK's own QGroundControl plan
import (its C++ core, through the native Python binding; a vehicle is needed to hold the plugin, so pymavlink
plays one by sending heartbeats), pymavlink's waypoint loader, the geojson package's validation, and fastkml's
validation against the OGC KML 2.2 schema."""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from pathlib import Path


def _free_udp_port() -> int:
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_DGRAM)) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def mavsdk_import_plan(path: Path) -> list:
    """MAVSDK's MissionRaw.import_qgroundcontrol_mission of `path`: its mission items (seq, frame, command,
    param1..4, x = lat * 1e7, y = lon * 1e7, z)."""
    from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe
    from mavsdk.plugins.mission_raw.mission_raw import MissionRaw
    from pymavlink import mavutil

    with contextlib.suppress(Exception):
        log_subscribe(lambda *a: True)  # MAVSDK's log lines handled (dropped): off the test's output
    port = _free_udp_port()
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    m.add_any_connection(f"udpin://127.0.0.1:{port}")
    stop = threading.Event()

    def heartbeats():
        out = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
        while not stop.is_set():
            out.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR, mavutil.mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0)
            time.sleep(0.05)
        out.close()

    t = threading.Thread(target=heartbeats, daemon=True)
    t.start()
    try:
        system = m.first_autopilot(20.0)
        assert system is not None, "MAVSDK saw no vehicle"
        plugin = MissionRaw(system)
        try:
            return list(plugin.import_qgroundcontrol_mission(str(path)).mission_items)
        finally:
            with contextlib.suppress(Exception):
                plugin.destroy()
    finally:
        stop.set()
        t.join(5)
        m.destroy()


def pymavlink_load_wpl(path: Path) -> list:
    """pymavlink's MAVWPLoader of a `QGC WPL 110` file: its MISSION_ITEM messages."""
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    return [loader.wp(i) for i in range(n)]


def geojson_valid(text: str):
    import geojson

    obj = geojson.loads(text)
    assert obj.is_valid, obj.errors()
    return obj


def kml_valid(path: Path) -> bool:
    from fastkml.validator import validate

    return validate(file_to_validate=Path(path)) is True
