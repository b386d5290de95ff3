"""Reading CVRPTW instances (placeholder: full validating reader comes next)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import vrplib

from hqts.instance import Instance, Rounding


def read_instance(path: str | Path, rounding: Rounding = "dimacs") -> Instance:
    p = Path(path)
    d = vrplib.read_instance(str(p), compute_edge_weights=False)
    n1 = int(d["dimension"])
    service = np.full(n1, float(d.get("service_time", 0)))
    service[0] = 0.0
    tw = np.asarray(d["time_window"], dtype=float)
    return Instance(
        name=str(d.get("name", p.stem)),
        coords=d["node_coord"],
        demand=d["demand"],
        ready=tw[:, 0],
        due=tw[:, 1],
        service=service,
        capacity=float(d["capacity"]),
        num_vehicles=int(d.get("vehicles", n1 - 1)),
        rounding=rounding,
        source=p,
    )
