"""Routers: strategies that order the stops of one route (paper §IV)."""

from hqts.routing.protocol import Router, RouteResult

__all__ = ["RouteResult", "Router"]
