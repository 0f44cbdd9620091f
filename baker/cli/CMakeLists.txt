# fas-bake and fas-eval command-line tools (argv -> BakeConfig -> formats + baker).
