"""OWL ontology files and SPARQL queries."""
