# deploy/k8s/proxy.yaml - the caching proxy (deploy/nginx.conf) in front of
# the Service. The template comes from a ConfigMap made from the file:
#   kubectl -n understory create configmap understory-nginx \
#       --from-file=nginx.conf.template=deploy/nginx.conf
# All three upstream entries point at the Service, which balances over the
# ready pods (readiness replaces nginx's per-replica passive health here).
# With an Ingress controller instead, drop this file and enable caching in
# the controller; the replicas' Cache-Control headers allow it.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: understory-proxy
  labels:
    app.kubernetes.io/name: understory-proxy
    app.kubernetes.io/component: proxy
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: understory-proxy
      app.kubernetes.io/component: proxy
  template:
    metadata:
      labels:
        app.kubernetes.io/name: understory-proxy
        app.kubernetes.io/component: proxy
    spec:
      # No Service-link variables (UNDERSTORY_SERVICE_HOST...) in the env.
      enableServiceLinks: false
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 101
        runAsGroup: 101
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: nginx
          image: nginx:1.25-bookworm
          # The image's entrypoint runs envsubst on the template into /tmp.
          args: ["nginx", "-c", "/tmp/nginx.conf", "-g", "daemon off;"]
          env:
            - { name: NGINX_ENVSUBST_TEMPLATE_DIR, value: /etc/nginx/templates }
            - { name: NGINX_ENVSUBST_OUTPUT_DIR, value: /tmp }
            - { name: UNDERSTORY_PROXY_LISTEN, value: "8080" }
            - { name: UNDERSTORY_REPLICA_1, value: "understory:80" }
            - { name: UNDERSTORY_REPLICA_2, value: "understory:80" }
            - { name: UNDERSTORY_REPLICA_3, value: "understory:80" }
            - { name: NGINX_STATE_DIR, value: /var/cache/nginx }
            - { name: NGINX_ACCESS_LOG, value: /dev/stdout }
          ports:
            - name: http
              containerPort: 8080
          livenessProbe:
            httpGet: { path: /nginx-healthz, port: http }
            periodSeconds: 10
          readinessProbe:
            httpGet: { path: /nginx-healthz, port: http }
            periodSeconds: 5
          lifecycle:
            # Let the endpoint removal propagate, then nginx's own graceful
            # quit (SIGQUIT) finishes open requests.
            preStop:
              exec:
                command: ["/bin/sh", "-c", "sleep 5; nginx -c /tmp/nginx.conf -s quit; sleep 5"]
          resources:
            requests: { cpu: 100m, memory: 64Mi }
            limits: { cpu: "1", memory: 256Mi }
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - { name: template, mountPath: /etc/nginx/templates, readOnly: true }
            - { name: cache, mountPath: /var/cache/nginx }
            - { name: tmp, mountPath: /tmp }
      volumes:
        - name: template
          configMap:
            name: understory-nginx
        - name: cache
          emptyDir:
            sizeLimit: 2Gi
        - name: tmp
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: understory-proxy
  labels:
    app.kubernetes.io/name: understory-proxy
spec:
  # LoadBalancer where the cluster has one; ClusterIP behind an Ingress.
  type: LoadBalancer
  selector:
    app.kubernetes.io/name: understory-proxy
    app.kubernetes.io/component: proxy
  ports:
    - name: http
      port: 80
      targetPort: http
