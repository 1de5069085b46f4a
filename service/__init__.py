"""HTTP API and command line of airspring-id.

The FastAPI application is ``service.app:app`` (``service.app.create_app`` for
a configured one); the ``airspring`` command is ``service.cli``. Importing this
package imports nothing else, so that each entry point loads only what it uses.
"""

from __future__ import annotations

__all__: list[str] = []
