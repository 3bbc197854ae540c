"""Code-generation providers, one per capability; each is listed in
:data:`derive.codegen.build.PROVIDERS`."""
