"""Routers: strategies that order the stops of one route (paper §IV)."""

from hqts.routing.protocol import RouteResult, Router

__all__ = ["RouteResult", "Router"]
