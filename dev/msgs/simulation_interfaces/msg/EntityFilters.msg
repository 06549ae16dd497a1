# Which entities a query takes: by name (a regular expression), category, tags and overlap.
string filter
EntityCategory[] categories
TagsFilter tags
Bounds bounds
