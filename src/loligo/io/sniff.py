"""What a file looks like from its first bytes, to say so when it is not the file a command expected."""

from __future__ import annotations

# First bytes of the formats a user may hand to the wrong command.
_SIGNATURES = (
    (b"HIERARCHY", "a BVH file"),
    (b"glTF", "a binary glTF (.glb) file"),
    (b"PK\x03\x04", "a zip archive (such as .npz)"),
    (b"\x93NUMPY", "a NumPy .npy file"),
)


def looks_like(head: bytes) -> str:
    """``"it looks like a BVH file"``, ``"it is empty"`` or ``"it starts with bytes 4c 54 45 53"``."""
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    for signature, what in _SIGNATURES:
        if text.startswith(signature):
            return f"it looks like {what}"
    if not head:
        return "it is empty"
    printable = all(32 <= c < 127 or c in b"\t\r\n" for c in text[:64])
    if printable and (text[:1] == b"{" or b"=" in text[:64]):
        return "it looks like a JSON or SJSON text file (such as .gltf or .acl.sjson)"
    return f"it starts with bytes {head[:8].hex(' ')}"
