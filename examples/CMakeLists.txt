# Examples: each a small program against the public API.
