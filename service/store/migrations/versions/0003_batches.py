"""Batches of fits, and each fit's file within its batch.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision: str | None = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "batches",
        sa.Column("id", sa.String(32), nullable=False),
        sa.Column("owner", sa.String(64), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("labels", sa.JSON(), nullable=False),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("total", sa.Integer(), nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_batches"),
    )
    op.create_index("ix_batches_owner_created_at", "batches", ["owner", "created_at"])
    with op.batch_alter_table("fits") as fits:
        fits.add_column(sa.Column("batch_id", sa.String(32)))
        fits.add_column(sa.Column("source", sa.Text()))
        fits.create_index("ix_fits_batch_id", ["batch_id"])


def downgrade() -> None:
    with op.batch_alter_table("fits") as fits:
        fits.drop_index("ix_fits_batch_id")
        fits.drop_column("source")
        fits.drop_column("batch_id")
    op.drop_table("batches")
