"""Fit jobs.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision: str | None = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "fits",
        sa.Column("id", sa.String(32), nullable=False),
        sa.Column("owner", sa.String(64), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True)),
        sa.Column("finished_at", sa.DateTime(timezone=True)),
        sa.Column("measurement_id", sa.String(32)),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("request_sha256", sa.String(64), nullable=False),
        sa.Column("options", sa.JSON(), nullable=False),
        sa.Column("labels", sa.JSON(), nullable=False),
        sa.Column("idempotency_key", sa.String(255)),
        sa.Column("result", sa.JSON()),
        sa.Column("error", sa.JSON()),
        sa.Column("progress", sa.JSON()),
        sa.Column("version", sa.String(32), nullable=False),
        sa.Column("elapsed_s", sa.Float()),
        sa.Column("attempts", sa.Integer(), nullable=False),
        sa.Column("lease_until", sa.DateTime(timezone=True)),
        sa.Column("worker", sa.String(128)),
        sa.ForeignKeyConstraint(
            ["measurement_id"],
            ["measurements.id"],
            name="fk_fits_measurement_id_measurements",
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name="pk_fits"),
        sa.UniqueConstraint("owner", "idempotency_key", name="uq_fits_owner_idempotency_key"),
    )
    op.create_index("ix_fits_status_created_at", "fits", ["status", "created_at"])
    op.create_index("ix_fits_owner_created_at", "fits", ["owner", "created_at"])


def downgrade() -> None:
    op.drop_table("fits")
