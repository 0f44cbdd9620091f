# CLI end-to-end tests (fas-bake on real and hostile inputs).
