/* dump_routes.c - the API's route table and error codes as JSON, for
 * routes_doc.py, which checks them against server/openapi.json and
 * docs/api.md (the table, the document and the docs cannot disagree). */
#include <stdio.h>
#include <string.h>

#include "api.h"
#include "http_route.h"

static void str_array(const char *const *a)
{
    printf("[");
    for (int i = 0; a && a[i]; i++)
        printf("%s\"%s\"", i ? ", " : "", a[i]);
    printf("]");
}

int main(void)
{
    printf("{\"routes\": [\n");
    for (size_t i = 0; i < api_nroutes; i++) {
        const http_route *r = &api_routes[i];
        char allow[64];
        http_allow_text(r->methods, allow, sizeof allow);
        printf("  {\"methods\": \"%s\", \"pattern\": \"%s\", \"metric\": \"%s\", \"valid\": %s, "
               "\"any_query\": %s, \"query\": ",
               allow, r->pattern, r->metric, http_pattern_valid(r->pattern) ? "true" : "false",
               r->query == http_any_query ? "true" : "false");
        str_array(r->query == http_any_query ? NULL : r->query);
        printf(", \"body_limit\": %zu, \"auth\": %s}%s\n", r->body_limit, r->auth ? "true" : "false",
               i + 1 < api_nroutes ? "," : "");
    }
    printf("],\n\"http_codes\": ");
    str_array(http_layer_codes);
    printf(",\n\"api_codes\": ");
    str_array(api_error_codes);
    printf("\n}\n");
    return 0;
}
