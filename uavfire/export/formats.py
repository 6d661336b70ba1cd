"""Mission files: QGroundControl ``.plan`` (JSON) and MAVLink ``QGC WPL 110`` text (docs/export.md).

Both hold the same items (:mod:`uavfire.export.mission`). Latitudes and longitudes
are written to 1e-8 degrees (about 1 mm), altitudes to 1 mm.
"""

from __future__ import annotations

import json

from uavfire.export.mission import FRAME_GLOBAL, NAV_WAYPOINT, LegMission, MissionItem

#: ``mission.firmwareType``: MAV_AUTOPILOT_ARDUPILOTMEGA or MAV_AUTOPILOT_PX4
FIRMWARE = {"ardupilot": 3, "px4": 12}
#: ``mission.vehicleType``: MAV_TYPE_QUADROTOR (the M300 RTK is a quadcopter)
VEHICLE_QUADROTOR = 2
PLAN_VERSION = 1
MISSION_VERSION = 2
#: QGC's AltitudeMode for a relative altitude (above home)
ALTITUDE_MODE_RELATIVE = 1
_LATLON = 8
_ALT = 3


def _params(it: MissionItem) -> list:
    """The seven MAVLink params: p1 (hold / loiter s) .. p4 (yaw, 0), latitude, longitude, altitude."""
    return [round(it.param1, _ALT), 0, 0, 0, round(it.lat_deg, _LATLON), round(it.lon_deg, _LATLON), round(it.alt_m, _ALT)]


def plan_document(leg: LegMission, *, cruise_mps: float, hover_mps: float, firmware: str = "ardupilot") -> dict:
    """A QGroundControl plan (``fileType`` Plan) of one leg, as a dict ready for JSON."""
    items = []
    for n, it in enumerate(leg.items, start=1):
        items.append({
            "AMSLAltAboveTerrain": None,
            "Altitude": round(it.alt_m, _ALT),
            "AltitudeMode": ALTITUDE_MODE_RELATIVE,
            "autoContinue": True,
            "command": it.command,
            "doJumpId": n,
            "frame": it.frame,
            "params": _params(it),
            "type": "SimpleItem",
        })
    return {
        "fileType": "Plan",
        "version": PLAN_VERSION,
        "groundStation": "QGroundControl",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "mission": {
            "cruiseSpeed": float(cruise_mps),
            "hoverSpeed": float(hover_mps),
            "firmwareType": FIRMWARE[firmware],
            "vehicleType": VEHICLE_QUADROTOR,
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "plannedHomePosition": [round(leg.home_lat_deg, _LATLON), round(leg.home_lon_deg, _LATLON),
                                    round(leg.home_alt_amsl_m, _ALT)],
            "items": items,
            "version": MISSION_VERSION,
        },
        "rallyPoints": {"points": [], "version": 2},
    }


def plan_text(leg: LegMission, **kw) -> str:
    """:func:`plan_document` as JSON text."""
    return json.dumps(plan_document(leg, **kw), indent=4) + "\n"


def wpl_text(leg: LegMission) -> str:
    """The leg as a ``QGC WPL 110`` file: line 0 is home (absolute altitude), then the items.

    Columns (tab-separated): index, current, frame, command, param1-4, latitude,
    longitude, altitude, autocontinue.
    """
    home = MissionItem(NAV_WAYPOINT, 0.0, 0.0, leg.home_alt_amsl_m, leg.home_lat_deg, leg.home_lon_deg,
                       frame=FRAME_GLOBAL)
    lines = ["QGC WPL 110"]
    for n, it in enumerate([home, *leg.items]):
        p = _params(it)
        cells = [n, 1 if n == 0 else 0, it.frame, it.command, *(f"{v:.{_ALT}f}" for v in p[:4]),
                 f"{p[4]:.{_LATLON}f}", f"{p[5]:.{_LATLON}f}", f"{p[6]:.{_ALT}f}", 1]
        lines.append("\t".join(str(c) for c in cells))
    return "\n".join(lines) + "\n"
