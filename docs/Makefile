# Build the docs offline, warnings as errors:  make -C docs html | doctest | clean
SPHINXBUILD ?= python -m sphinx
SPHINXOPTS  ?= -W --keep-going
BUILDDIR    ?= _build

.PHONY: html doctest clean

html:
	$(SPHINXBUILD) $(SPHINXOPTS) -b html . $(BUILDDIR)/html

doctest:
	$(SPHINXBUILD) $(SPHINXOPTS) -b doctest . $(BUILDDIR)/doctest

clean:
	rm -rf $(BUILDDIR) auto_examples _gallery_src api/generated api/modules api/toc.rst.inc \
	       reproduction_table.inc sg_execution_times.rst
