"""The browser page: GET / and (mounted by create_app) its files under /static. No session needed."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Response
from fastapi.responses import FileResponse, HTMLResponse

STATIC = Path(__file__).parent.parent / "static"

router = APIRouter()


@router.get("/", include_in_schema=False)
def index() -> Response:
    page = STATIC / "index.html"
    if page.is_file():
        return FileResponse(page)
    return HTMLResponse("<!doctype html><title>plclab HMI</title><p>The HMI page is not installed.</p>")
