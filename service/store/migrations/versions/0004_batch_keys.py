"""Each batch's Idempotency-Key and the digest of its request.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision: str | None = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("batches") as batches:
        batches.add_column(sa.Column("idempotency_key", sa.String(255)))
        batches.add_column(sa.Column("request_sha256", sa.String(64)))
        batches.create_unique_constraint(
            "uq_batches_owner_idempotency_key", ["owner", "idempotency_key"]
        )


def downgrade() -> None:
    with op.batch_alter_table("batches") as batches:
        batches.drop_constraint("uq_batches_owner_idempotency_key", type_="unique")
        batches.drop_column("request_sha256")
        batches.drop_column("idempotency_key")
