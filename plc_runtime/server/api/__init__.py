"""The engineering API over HTTP: status, statistics, programs, online change, variables, forcing, tags.

`create_app(runtime, token, hosts)` builds a FastAPI application around one Runtime (no module
state, so tests build one per runtime): one router per resource (status, programs, plc,
variables, tags, events), which take the runtime and the app's services from app.state through
dependencies (deps), and one exception table (errors) that answers the domain exceptions the
routes raise. `serve(runtime, token)` runs it with uvicorn on its own thread beside the scan
thread, which is how `plclab runtime` starts it, with the token `load_token` keeps in the
project's state directory. Every request passes `Guard` first (Host header, browser origin);
changes, validate and the event stream need the token. Route handlers are plain functions that
FastAPI runs on its thread pool: every Runtime method is thread-safe and returns quickly, except
deploy, which compiles first; the runtime serializes deploys, so two never race over the sources
(the second is answered 503 at once).
The route reference is docs/engineering-api.md; /openapi.json is generated from the models.
"""

from plc_runtime.server.api.app import create_app
from plc_runtime.server.api.events import EVENT_QUEUE, EventStream
from plc_runtime.server.api.guard import ApiToken, Hosts, load_token
from plc_runtime.server.api.serving import serve

__all__ = [
    "EVENT_QUEUE",
    "ApiToken",
    "EventStream",
    "Hosts",
    "create_app",
    "load_token",
    "serve",
]
