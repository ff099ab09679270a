# The doc-test: every shell line of README.md and docs/*.md that is safe to run (not marked
# <!-- doctest: skip REASON --> and not a synopsis); prints how many it ran. docs/studies.md.
.PHONY: test-docs
test-docs: build
	$(PY) -m satmd_tools.cli.doctest_shell
TEST_TARGETS += test-docs
