"""Running agents on tasks and writing what people look at: speed, videos, reports."""
