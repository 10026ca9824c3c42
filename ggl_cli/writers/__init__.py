"""Writers: frames to PNG/JPEG files, written atomically (temp file, then rename)."""
