# deploy/k8s/service.yaml - one stable address for the replicas
# (http://understory.<namespace>.svc), used by the proxy (proxy.yaml) or an
# Ingress. Only ready pods (readinessProbe /readyz) receive traffic.
apiVersion: v1
kind: Service
metadata:
  name: understory
  labels:
    app.kubernetes.io/name: understory
    app.kubernetes.io/component: server
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: understory
    app.kubernetes.io/component: server
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
